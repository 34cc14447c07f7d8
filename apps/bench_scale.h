// `roomex bench scale --out FILE.json`: the paper's claim measured (issue 12). Generated
// office floors of 4 to 256 rooms (sim/world_generator.h) and the bundled office are
// explored in rooms, 2d and global3d mode, each run in a child process of its own (so
// that its peak memory is its own); per run: status, scans, path, explored fraction,
// coverage and coverage of the oracle, peak RSS and its breakdown by part, the largest
// voxel model, the median and p95 per scan of each stage and of the whole decision, and
// wall time. Prints a table and the targets with their measured values, writes FILE.json
// and three plots into <FILE stem>_figures/: decision time and peak memory against
// building size, coverage against scans.
#pragma once

namespace roomex::app {

// argv[0] = "roomex", argv[1] = "bench", argv[2] = "scale", then options. Returns 0 when
// every run finished (whatever its targets), 1 when a run failed.
int BenchScale(int argc, char** argv);

}  // namespace roomex::app

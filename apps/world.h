// `roomex world generate --rooms N --seed S --out FILE.yaml`: a seeded office floor of N
// rooms along corridors, with furniture and its true rooms (sim/world_generator.h), for
// `roomex explore --world FILE.yaml` and the scale benchmark.
#pragma once

namespace roomex::app {

// argv[0] = "roomex", argv[1] = "world", argv[2] = "generate", then options. Returns 0
// on success; misuse throws UsageError (the caller prints it).
int WorldMain(int argc, char** argv);

}  // namespace roomex::app

// `roomex bench rooms DIR --out FILE.json`: room detection scored against ground-truth
// floor-plan segmentations (issue 3). For every map NAME.png in DIR with a
// NAME_gt_segmentation.png beside it (and its NAME_furnitures.png variant, scored against
// the same ground truth), the world is built from the floor plan, explored in simulation
// in rooms mode, and the detected rooms are rasterised and scored (sim/room_score.h).
// Output: a table on the terminal, FILE.json (per-map rows and the means), and one
// picture per map in <FILE stem>_figures/.
#pragma once

namespace roomex::app {

// argv[0] = "roomex", argv[1] = "bench", argv[2] = "rooms", argv[3] = DIR, then options.
// Returns 0 on success, 2 on misuse (with the usage text), 1 when a file is bad or a map
// could not be run (the message names it).
int BenchRooms(int argc, char** argv);

}  // namespace roomex::app

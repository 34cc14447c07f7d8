// Ground truth from the world mesh: 2D grids of a height band, the area a robot could
// explore, and the robot's own collision map.
#pragma once

#include "sim/world.h"
#include "stages/grid.h"

namespace roomex::sim {

// Marks occupied every cell that a triangle of `mesh` touches within [z_min, z_max].
OccupancyGrid RasterizeBand(const TriangleMesh& mesh, double z_min_m, double z_max_m,
                            const GridOptions& options);

struct GroundTruth {
  // Free area at scanner height connected to the start (the region a scanner-height
  // exploration polygon can cover), in m^2.
  double reachable_free_area_m2 = 0.0;
  int reachable_free_cells = 0;
};
GroundTruth ComputeGroundTruth(const World& world, double scanner_height_m,
                               double half_band_m, double resolution_m);

}  // namespace roomex::sim

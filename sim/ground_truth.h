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
  // Free area at scanner height that the robot can explore, in m^2: connected to the
  // start at scanner height and within the robot's radius of a spot its body can reach
  // from the start (through no gap narrower than the robot). Without a collision grid,
  // the connected area itself.
  double reachable_free_area_m2 = 0.0;
  int reachable_free_cells = 0;
  // Free area at scanner height connected to the start through gaps of any width (what
  // a point robot could cover), in m^2.
  double connected_free_area_m2 = 0.0;
};
// `robot_collision`: the robot's own collision grid with its traversable mask (see
// sim/robot.h), or null.
GroundTruth ComputeGroundTruth(const World& world, double scanner_height_m,
                               double half_band_m, double resolution_m,
                               const OccupancyGrid* robot_collision = nullptr);

}  // namespace roomex::sim

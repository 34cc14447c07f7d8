// Where to stand to enter a detected room the robot has not been in yet, so that its 3D
// phase can start: the reachable spot inside the room's polygon with the most clearance
// from obstacles (ties broken towards the shorter path).
#pragma once

#include <optional>
#include <vector>

#include "stages/grid.h"
#include "stages/plan.h"
#include "stages/rooms.h"
#include "stages/types.h"

namespace roomex {

struct RoomEntryOptions {
  double step_cells = 2.0;          // search spacing, in cells of the 2D grid
  double spent_radius_m = 0.5;      // spots this close to a goal that failed are skipped
  double path_weight = 0.01;        // score = clearance_m - path_weight * path_m
  int max_attempts = 3;             // spots tried before a room counts as one that cannot be entered
  // Every field, by its config key.
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("step_cells", step_cells);
    v("spent_radius_m", spent_radius_m);
    v("path_weight", path_weight);
    v("max_attempts", max_attempts);
  }
  void Validate() const;            // throws std::invalid_argument naming the field
};

class RoomEntry {
 public:
  explicit RoomEntry(const RoomEntryOptions& options);
  // The spot, or nothing when no spot inside the room can be reached. `unreachable` are
  // goals the robot reported it could not reach.
  std::optional<Vec2> Run(const Room& room, const OccupancyGrid& grid,
                          const DistanceField& distances,
                          const std::vector<Vec2>& unreachable) const;

 private:
  RoomEntryOptions options_;
};

}  // namespace roomex

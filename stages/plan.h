// Plan: shortest paths on an occupancy grid's traversable cells (8-connected).
// A* for one goal; a Dijkstra distance field for the path lengths d_j to many goals.
#pragma once

#include <limits>
#include <vector>

#include "stages/grid.h"

namespace roomex {

enum class PlanStatus { kOk, kStartBlocked, kGoalBlocked, kNoPath };
const char* ToString(PlanStatus s);

struct PlanResult {
  PlanStatus status = PlanStatus::kNoPath;
  std::vector<Vec2> path_world;  // start ... goal, shortened by line of sight
  double length_m = 0.0;         // length of path_world
};

// The start cell may be non-traversable (a robot grazing an inflated obstacle): the
// search then starts from the nearest traversable cell within `start_snap_m`.
struct PlanOptions {
  double start_snap_m = 0.3;
  // When no traversable cell lies within start_snap_m (the robot stands where obstacles
  // seen since make its spot look too narrow, e.g. among chairs), the search starts from
  // the nearest traversable cell reachable over cells that are merely not occupied,
  // within this path length. The robot got there, so it can get out; without this the
  // whole map looks unreachable and the exploration ends early.
  double escape_m = 1.5;
  // Optimistic planning: paths may cross cells not yet explored (unless near an
  // observed obstacle), as frontier planners do; the goal itself must be traversable.
  // Off by default: on the IPA maps it sent the robot into pockets it then could not
  // plan out of, and lowered room recall on the furnished maps (see the closing notes).
  bool unknown_is_free = false;
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("start_snap_m", start_snap_m);
    v("escape_m", escape_m);
    v("unknown_is_free", unknown_is_free);
  }
  void Validate() const;
};

PlanResult PlanPath(const OccupancyGrid& grid, const Vec2& start, const Vec2& goal,
                    const PlanOptions& options = {});

// Path lengths from `start` to every traversable cell (infinity where unreachable).
class DistanceField {
 public:
  DistanceField(const OccupancyGrid& grid, const Vec2& start, const PlanOptions& options = {});
  double DistanceM(const Vec2& p_world) const;  // infinity if unreachable
  bool start_ok() const { return start_ok_; }

 private:
  const OccupancyGrid* grid_;
  std::vector<float> dist_m_;
  bool start_ok_ = false;
};

}  // namespace roomex

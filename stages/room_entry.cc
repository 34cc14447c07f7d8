#include "stages/room_entry.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "stages/places.h"
#include "stages/ring.h"

namespace roomex {

void RoomEntryOptions::Validate() const {
  RequireOption(step_cells >= 1.0 && step_cells <= 100.0, "room_entry.step_cells",
                "must be in [1, 100]");
  RequireOption(spent_radius_m >= 0.0 && spent_radius_m <= 10.0, "room_entry.spent_radius_m",
                "must be in [0, 10] m");
  RequireOption(path_weight >= 0.0 && path_weight <= 1.0, "room_entry.path_weight",
                "must be in [0, 1]");
  RequireOption(max_attempts >= 1 && max_attempts <= 100, "room_entry.max_attempts",
                "must be in [1, 100]");
}

RoomEntry::RoomEntry(const RoomEntryOptions& options) : options_(options) {
  options_.Validate();
}

std::optional<Vec2> RoomEntry::Run(const Room& room, const OccupancyGrid& grid,
                                   const DistanceField& distances,
                                   const std::vector<Vec2>& unreachable) const {
  const Ring2& ring = room.polygon;
  const Eigen::AlignedBox3d& box = room.cuboid;
  const double step = options_.step_cells * grid.resolution_m();
  const double w = options_.path_weight;
  const NearPlaces spent(unreachable, options_.spent_radius_m);
  // The spots, each with its score's upper bound (the path no shorter than the straight
  // line), in the order of the bound: the path lengths are looked up best bound first,
  // until no spot left could beat the best score found, so a large room's far end (and
  // the search out to it) is not paid for. Ties go to the first spot in scan order, as
  // if every spot were scored.
  struct Spot {
    double bound, clearance_m;
    int order;
    Vec2 xy;
  };
  std::vector<Spot> spots;
  for (double y = box.min().y(); y <= box.max().y(); y += step)
    for (double x = box.min().x(); x <= box.max().x(); x += step) {
      const Vec2 p(x, y);
      if (!PointInRing(ring, p) || spent.Near(p)) continue;
      const double clearance = grid.DistanceToObstacleM(grid.ToCell(p));
      spots.push_back({clearance - w * distances.LowerBoundM(p), clearance,
                       static_cast<int>(spots.size()), p});
    }
  std::sort(spots.begin(), spots.end(), [](const Spot& a, const Spot& b) {
    return a.bound > b.bound || (a.bound == b.bound && a.order < b.order);
  });
  double best_score = -std::numeric_limits<double>::infinity();
  int best_order = -1;
  Vec2 best_xy = Vec2::Zero();
  for (const Spot& s : spots) {
    if (s.bound < best_score || !std::isfinite(s.bound)) break;
    const double path_m = distances.DistanceM(s.xy);
    if (!std::isfinite(path_m)) continue;
    // (The score may be below zero: a far room's path term outweighs its clearance.)
    const double score = s.clearance_m - w * path_m;
    if (score > best_score || (score == best_score && s.order < best_order))
      best_score = score, best_order = s.order, best_xy = s.xy;
  }
  if (best_order < 0) return std::nullopt;
  return best_xy;
}

}  // namespace roomex

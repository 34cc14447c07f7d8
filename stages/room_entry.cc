#include "stages/room_entry.h"

#include <cmath>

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
  const NearPlaces spent(unreachable, options_.spent_radius_m);
  double best_score = -1.0;
  Vec2 best_xy = Vec2::Zero();
  for (double y = box.min().y(); y <= box.max().y(); y += step)
    for (double x = box.min().x(); x <= box.max().x(); x += step) {
      const Vec2 p(x, y);
      if (!PointInRing(ring, p) || !std::isfinite(distances.DistanceM(p))) continue;
      if (spent.Near(p)) continue;
      const double clearance = grid.DistanceToObstacleM(grid.ToCell(p));
      const double score = clearance - options_.path_weight * distances.DistanceM(p);
      if (score > best_score) best_score = score, best_xy = p;
    }
  if (best_score < 0) return std::nullopt;
  return best_xy;
}

}  // namespace roomex

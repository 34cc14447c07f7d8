#include "pipeline/options.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace roomex {

const char* ToString(ExploreMode m) {
  for (const EnumChoice<ExploreMode>& c : EnumChoices(m))
    if (c.value == m) return c.name;
  return "?";
}

bool ParseExploreMode(const std::string& s, ExploreMode* out) {
  for (const EnumChoice<ExploreMode>& c : EnumChoices(ExploreMode::kRooms))
    if (s == c.name) {
      *out = c.value;
      return true;
    }
  return false;
}

void ExploreOptions::Validate() const {
  RequireOption(max_scans >= 0 && max_scans <= kMaxScansCeiling, "explore.max_scans",
                "must be in [0, 100000] (0 = no fixed limit)");
  RequireOption(auto_scans_per_m2 > 0.0 && auto_scans_per_m2 <= 100.0,
                "explore.auto_scans_per_m2", "must be in (0, 100]");
  RequireOption(max_scans_per_room >= 1 && max_scans_per_room <= 1000,
                "explore.max_scans_per_room", "must be in [1, 1000]");
  RequireOption(max_goal_repeats >= 1 && max_goal_repeats <= 100, "explore.max_goal_repeats",
                "must be in [1, 100]");
  RequireOption(stall_scans >= 0 && stall_scans <= 10000, "explore.stall_scans",
                "must be in [0, 10000] (0 = off)");
  RequireOption(stall_min_area_m2 >= 0.0 && stall_min_area_m2 <= 1e4,
                "explore.stall_min_area_m2", "must be in [0, 10000] m^2");
}

int ExploreOptions::ScanLimit(double explored_area_m2) const {
  if (max_scans > 0) return max_scans;
  const double area = std::isfinite(explored_area_m2) ? std::max(0.0, explored_area_m2) : 0.0;
  return static_cast<int>(std::min<double>(kMaxScansCeiling, 200.0 + auto_scans_per_m2 * area));
}

void PipelineOptions::Validate() const {
  sensor.Validate();
  registration.Validate();
  slice.Validate();
  vectorize.Validate();
  polygon.Validate();
  grid.Validate();
  plan.Validate();
  nbv2d.Validate();
  rooms.Validate();
  grid_rooms.Validate();
  voxel.Validate();
  body.Validate();
  nbv3d.Validate();
  room_entry.Validate();
  dense.Validate();
  explore.Validate();
  // The planner's grid: finer than 2 cm costs seconds per scan on a 500 m^2 office and
  // buys nothing (the robot's radius is tens of centimetres).
  RequireOption(grid.resolution_m >= 0.02, "grid.resolution_m",
                "must be at least 0.02 m for the planner's map (" +
                    std::to_string(grid.resolution_m) + " m would cost seconds per scan)");
  RequireOption(nbv2d.candidate_distance_m > sensor.min_range_m, "nbv2d.candidate_distance_m",
                "must exceed sensor.min_range_m (paper section 2)");
}

}  // namespace roomex

// Slice (paper section 2 and 3.1): cut height bands out of a 3D scan and turn each into
// a range profile in n uniformly spaced world-frame directions around the scanner.
#pragma once

#include <vector>

#include "stages/types.h"

namespace roomex {

// Ranges in n directions from `origin_world`, direction k at angle AngleRad(k) in
// [-pi, pi) of the world frame. A direction without a return holds NaN.
struct RangeProfile {
  Vec2 origin_world = Vec2::Zero();
  std::vector<double> range_m;
  int size() const { return static_cast<int>(range_m.size()); }
  double AngleRad(int k) const;
  bool Valid(int k) const;          // a finite return in direction k
  Vec2 PointWorld(int k) const;     // the return of direction k in the world plane
  int ValidCount() const;
};

struct SliceOptions {
  int num_directions = 720;          // n: directions in a range profile (0.5 deg)
  double half_band_m = 0.05;         // scanner band: sensor height +- this
  double room_band_min_m = 2.0;      // high band for room walls, above the floor
  double room_band_max_m = 2.3;      // high band, upper end
  double obstacle_min_m = 0.05;      // obstacle band for the occupancy grid, above floor
  double obstacle_max_m = 1.5;       // obstacle band, upper end (robot height)
  double max_range_m = 30.0;         // returns beyond this are ignored
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("num_directions", num_directions);
    v("half_band_m", half_band_m);
    v("room_band_min_m", room_band_min_m);
    v("room_band_max_m", room_band_max_m);
    v("obstacle_min_m", obstacle_min_m);
    v("obstacle_max_m", obstacle_max_m);
    v("max_range_m", max_range_m);
  }
  void Validate() const;             // throws std::invalid_argument naming the field
};

struct SliceResult {
  RangeProfile scanner_band;         // at the scanner's height
  RangeProfile room_band;            // the high band used for room walls
  std::vector<Vec2> obstacles_world; // points of the obstacle band, world x-y
  int dropped_nonfinite = 0;         // NaN / infinite points dropped
  StageStatus status = StageStatus::kOk;
};

class Slice {
 public:
  explicit Slice(const SliceOptions& options);
  SliceResult Run(const Scan& scan) const;
  const SliceOptions& options() const { return options_; }

 private:
  SliceOptions options_;
};

}  // namespace roomex

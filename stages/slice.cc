#include "stages/slice.h"

#include "stages/types.h"

#include <pcl/common/transforms.h>
#include <pcl/filters/passthrough.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace roomex {
namespace {

RangeProfile EmptyProfile(int n, const Vec2& origin) {
  RangeProfile p;
  p.origin_world = origin;
  p.range_m.assign(n, std::numeric_limits<double>::quiet_NaN());
  return p;
}

// Keeps the nearest return per direction.
void AddToProfile(const Cloud& band, double max_range_m, RangeProfile* profile) {
  const int n = profile->size();
  const double step = 2.0 * kPi / n;
  for (const auto& pt : band) {
    const double dx = pt.x - profile->origin_world.x();
    const double dy = pt.y - profile->origin_world.y();
    const double r = std::hypot(dx, dy);
    if (r <= 1e-6 || r > max_range_m) continue;
    int k = static_cast<int>(std::floor((std::atan2(dy, dx) + kPi) / step));
    k = std::min(std::max(k, 0), n - 1);
    double& cur = profile->range_m[k];
    if (!(cur <= r)) cur = r;  // NaN or farther
  }
}

Cloud::Ptr Band(const Cloud::Ptr& world, double z_min, double z_max) {
  Cloud::Ptr out(new Cloud);
  pcl::PassThrough<pcl::PointXYZ> pass;
  pass.setInputCloud(world);
  pass.setFilterFieldName("z");
  pass.setFilterLimits(static_cast<float>(z_min), static_cast<float>(z_max));
  pass.filter(*out);
  return out;
}
}  // namespace

double RangeProfile::AngleRad(int k) const {
  return -kPi + (k + 0.5) * 2.0 * kPi / static_cast<double>(range_m.size());
}
bool RangeProfile::Valid(int k) const { return std::isfinite(range_m[k]); }
Vec2 RangeProfile::PointWorld(int k) const {
  const double a = AngleRad(k);
  return origin_world + range_m[k] * Vec2(std::cos(a), std::sin(a));
}
int RangeProfile::ValidCount() const {
  int c = 0;
  for (int k = 0; k < size(); ++k) c += Valid(k);
  return c;
}

void SliceOptions::Validate() const {
  RequireOption(num_directions >= 8 && num_directions <= 100000, "slice.num_directions",
          "must be in [8, 100000]");
  RequireOption(half_band_m > 0.0 && half_band_m <= 1.0, "slice.half_band_m", "must be in (0, 1]");
  RequireOption(room_band_min_m >= 0.0, "slice.room_band_min_m", "must be >= 0");
  RequireOption(room_band_max_m > room_band_min_m, "slice.room_band_max_m", "must be > room_band_min_m");
  RequireOption(obstacle_min_m >= 0.0, "slice.obstacle_min_m", "must be >= 0");
  RequireOption(obstacle_max_m > obstacle_min_m, "slice.obstacle_max_m", "must be > obstacle_min_m");
  RequireOption(max_range_m > 0.0, "slice.max_range_m", "must be > 0");
}

Slice::Slice(const SliceOptions& options) : options_(options) { options_.Validate(); }

SliceResult Slice::Run(const Scan& scan) const {
  SliceResult out;
  const Eigen::Vector3d origin = scan.T_world_sensor.translation();
  const Vec2 origin_xy = origin.head<2>();
  out.scanner_band = EmptyProfile(options_.num_directions, origin_xy);
  out.room_band = EmptyProfile(options_.num_directions, origin_xy);
  if (!scan.points_sensor || scan.points_sensor->empty()) {
    out.status = StageStatus::kEmptyInput;
    return out;
  }
  // Drop NaN / infinite points (and count them) before anything else sees them.
  Cloud::Ptr finite(new Cloud);
  finite->reserve(scan.points_sensor->size());
  for (const auto& p : *scan.points_sensor) {
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      finite->push_back(p);
    else
      ++out.dropped_nonfinite;
  }
  if (finite->empty()) {
    out.status = StageStatus::kEmptyInput;
    return out;
  }
  Cloud::Ptr world(new Cloud);
  pcl::transformPointCloud(*finite, *world, scan.T_world_sensor.matrix().cast<float>());

  AddToProfile(*Band(world, origin.z() - options_.half_band_m, origin.z() + options_.half_band_m),
               options_.max_range_m, &out.scanner_band);
  AddToProfile(*Band(world, options_.room_band_min_m, options_.room_band_max_m),
               options_.max_range_m, &out.room_band);
  const Cloud::Ptr obstacles = Band(world, options_.obstacle_min_m, options_.obstacle_max_m);
  out.obstacles_world.reserve(obstacles->size());
  for (const auto& p : *obstacles) out.obstacles_world.emplace_back(p.x, p.y);
  return out;
}

}  // namespace roomex

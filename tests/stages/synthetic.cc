#include "tests/stages/synthetic.h"

#include <cmath>
#include <limits>
#include <random>

namespace roomex::test {
namespace {
Segment2 S(double ax, double ay, double bx, double by) { return {{ax, ay}, {bx, by}}; }
}  // namespace

Walls RectangleRoom(double w, double h) {
  return {{S(0, 0, w, 0), S(w, 0, w, h), S(w, h, 0, h), S(0, h, 0, 0)}, 2.6};
}

// An L: a 2 m wide corridor from (0,0) to (8,2), turning up at x in [6, 8] to y = 8.
Walls LShapedCorridor() {
  return {{S(0, 0, 8, 0), S(8, 0, 8, 8), S(8, 8, 6, 8), S(6, 8, 6, 2), S(6, 2, 0, 2), S(0, 2, 0, 0)},
          2.6};
}

Walls TwoRoomsWithDoor(double lo, double hi) {
  return {{S(0, 0, 9, 0), S(9, 0, 9, 4), S(9, 4, 0, 4), S(0, 4, 0, 0), S(5, 0, 5, lo), S(5, hi, 5, 4)},
          2.6};
}

double CastRay2d(const Walls& w, const Vec2& o, double a) {
  const Vec2 d(std::cos(a), std::sin(a));
  double best = std::numeric_limits<double>::infinity();
  for (const Segment2& s : w.segs) {
    const Vec2 e = s.b - s.a;
    const double den = d.x() * e.y() - d.y() * e.x();
    if (std::abs(den) < 1e-12) continue;
    const Vec2 q = s.a - o;
    const double t = (q.x() * e.y() - q.y() * e.x()) / den;
    const double u = (q.x() * d.y() - q.y() * d.x()) / den;
    if (t > 1e-9 && u >= 0 && u <= 1) best = std::min(best, t);
  }
  return best;
}

Scan SyntheticScan(const Walls& w, const ScanSpec& spec, int id) {
  Scan scan;
  scan.id = id;
  scan.T_world_sensor = Eigen::Isometry3d::Identity();
  scan.T_world_sensor.translation() = Eigen::Vector3d(spec.origin.x(), spec.origin.y(), spec.sensor_height_m);
  scan.points_sensor.reset(new Cloud);
  std::mt19937 rng(spec.seed);
  std::normal_distribution<double> noise(0.0, spec.noise_sigma_m > 0 ? spec.noise_sigma_m : 1.0);
  for (int i = 0; i < spec.azimuths; ++i) {
    const double a = -kPi + (i + 0.5) * 2 * kPi / spec.azimuths;
    const double r = CastRay2d(w, spec.origin, a);
    if (!std::isfinite(r)) continue;
    for (double e_deg : spec.elevations_deg) {
      const double e = e_deg * kPi / 180.0;
      const double dist3 = r / std::cos(e);
      const double z = spec.sensor_height_m + r * std::tan(e);
      if (z < 0 || z > w.height_m || dist3 > spec.max_range_m) continue;
      const double rn = dist3 + (spec.noise_sigma_m > 0 ? noise(rng) : 0.0);
      const Eigen::Vector3d dir(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
      const Eigen::Vector3d p = rn * dir;
      scan.points_sensor->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    }
  }
  scan.points_sensor->width = static_cast<std::uint32_t>(scan.points_sensor->size());
  scan.points_sensor->height = 1;
  return scan;
}

namespace {
// Entry and exit of the ray o + t d through `b`; false if it misses.
bool Slab(const Eigen::AlignedBox3d& b, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
          double* t_in, double* t_out) {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (o[k] < b.min()[k] || o[k] > b.max()[k]) return false;
      continue;
    }
    double a = (b.min()[k] - o[k]) / d[k], c = (b.max()[k] - o[k]) / d[k];
    if (a > c) std::swap(a, c);
    lo = std::max(lo, a);
    hi = std::min(hi, c);
  }
  *t_in = lo;
  *t_out = hi;
  return lo <= hi;
}
}  // namespace

double CastRay3d(const BoxWorld& w, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double t_in, t_out;
  double best = std::numeric_limits<double>::infinity();
  if (Slab(w.room, o, d, &t_in, &t_out) && t_out > 0) best = t_out;
  for (const auto& s : w.solids)
    if (Slab(s, o, d, &t_in, &t_out) && t_in > 1e-9) best = std::min(best, t_in);
  return best;
}

Scan BoxWorldScan(const BoxWorld& w, const Vec2& xy, const SensorOptions& sensor, int id) {
  Scan scan;
  scan.id = id;
  scan.stamp_s = id;
  const Eigen::Vector3d o(xy.x(), xy.y(), sensor.mount_height_m);
  scan.T_world_sensor = Eigen::Isometry3d::Identity();
  scan.T_world_sensor.translation() = o;
  scan.points_sensor = std::make_shared<Cloud>();
  constexpr double kDeg = M_PI / 180.0;
  for (double el : sensor.Elevations())
    for (double az : sensor.Azimuths()) {
      const Eigen::Vector3d d(std::cos(el * kDeg) * std::cos(az * kDeg),
                              std::cos(el * kDeg) * std::sin(az * kDeg), std::sin(el * kDeg));
      const double r = CastRay3d(w, o, d);
      if (!(r >= sensor.min_range_m && r <= sensor.max_range_m)) continue;
      const Eigen::Vector3d p = r * d;
      scan.points_sensor->points.emplace_back(static_cast<float>(p.x()),
                                              static_cast<float>(p.y()),
                                              static_cast<float>(p.z()));
    }
  scan.points_sensor->width = static_cast<std::uint32_t>(scan.points_sensor->size());
  scan.points_sensor->height = 1;
  return scan;
}

}  // namespace roomex::test

// Plain data passed between the stages. Frames and units are in the names:
// `_world` is the fixed map frame (z up, floor at z = 0), `_sensor` the scanner frame,
// lengths are metres, angles radians unless a name says otherwise.
#pragma once

#include <algorithm>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace roomex {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Vec2 = Eigen::Vector2d;

// One 3D scan taken from a standing position.
struct Scan {
  int id = 0;                                              // unique, increasing
  double stamp_s = 0.0;                                    // time of the scan
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();
  Cloud::Ptr points_sensor;                                // points in the sensor frame
  // The motion the odometry integrated since the previous scan: its path length and the
  // sum of its turns' magnitudes (a winding path is longer than its displacement); NaN
  // when unknown (a recording's poses alone).
  double odometry_driven_m = std::numeric_limits<double>::quiet_NaN();
  double odometry_turned_rad = std::numeric_limits<double>::quiet_NaN();
};

// A planar robot pose in the world frame.
struct Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
  Vec2 xy() const { return {x_m, y_m}; }
};

// The robot's planar pose under a sensor pose: the sensor's x, y and heading (the yaw of
// its x axis projected on the floor).
Pose2 RobotPoseOf(const Eigen::Isometry3d& T_world_sensor);

// A straight edge in the world plane; a line segment from `a` to `b`.
struct Segment2 {
  Vec2 a = Vec2::Zero();
  Vec2 b = Vec2::Zero();
  double length() const { return (b - a).norm(); }
  Vec2 mid() const { return 0.5 * (a + b); }
};
// The z of a x b: positive when b turns counter-clockwise from a.
inline double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
// Distance from p to the nearest point of s (to s.a when s has no length).
inline double PointSegmentDistance(const Vec2& p, const Segment2& s) {
  const Vec2 d = s.b - s.a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - s.a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (s.a + t * d - p).norm();
}

// Hash and exact equality of points, for maps keyed by a vertex that several edges share
// bit for bit (chaining a polygon's boundary edges end to start).
struct ExactPointHash {
  std::size_t operator()(const Vec2& p) const {
    return std::hash<double>()(p.x()) * 1000003u ^ std::hash<double>()(p.y());
  }
};
struct ExactPointEqual {
  bool operator()(const Vec2& a, const Vec2& b) const { return a.x() == b.x() && a.y() == b.y(); }
};

// A simple polygon: vertices in order, no repeated closing vertex.
using Ring2 = std::vector<Vec2>;

// A region of the plane: one counter-clockwise outer ring, clockwise holes.
struct PolygonWithHoles2 {
  Ring2 outer;
  std::vector<Ring2> holes;
};

// Option validation: throws std::invalid_argument("<field>: <what>") unless `ok`. Every
// Options::Validate() names its fields as "<section>.<field>".
void RequireOption(bool ok, const std::string& field, const std::string& what);

// The config names of an enum's values: each enum used in an Options struct has a free
// function `std::vector<EnumChoice<E>> EnumChoices(E)` beside it (found by ADL).
template <typename E>
struct EnumChoice {
  const char* name;
  E value;
};

// One 64-bit hash key for a cell (ix, iy) of any planar hash grid: ix in the high 32 bits,
// iy's low 32 bits below (distinct for |ix|, |iy| < 2^31; shifted as unsigned, since a
// negative signed value shifted left is undefined before C++20).
inline std::int64_t CellKey(std::int64_t ix, std::int64_t iy) {
  return static_cast<std::int64_t>((static_cast<std::uint64_t>(ix) << 32) ^
                                   (static_cast<std::uint64_t>(iy) & 0xffffffffu));
}

// Result of a stage that can refuse its input.
enum class StageStatus { kOk, kEmptyInput, kInvalidInput };

}  // namespace roomex

// Known-answer tests for the simulated scanner: scans from the centre of box_room (a
// 6 m x 4 m room whose 0.12 m walls have inner faces at x = 0.06, 5.94 and y = 0.06,
// 3.94, floor top at z = 0, ceiling bottom at z = 2.6) land on those faces at the
// analytic ranges; ray counts, range limits, seeded noise, the pan-tilt pattern, the
// sensor pose and single-ray casts.
#include "sim/scanner.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/world.h"
#include "stages/sensor.h"
#include "stages/types.h"

namespace roomex::sim {
namespace {

constexpr double kDeg = kDegToRad;
constexpr double kInf = std::numeric_limits<double>::infinity();

// box_room's inner faces (see data/worlds/box_room.yaml: walls on the centreline
// rectangle [0, 6] x [0, 4], 0.12 m thick; floor top at 0, ceiling bottom at 2.6).
constexpr double kXMin = 0.06, kXMax = 5.94, kYMin = 0.06, kYMax = 3.94;
constexpr double kZFloor = 0.0, kZCeiling = 2.6;
const Eigen::Vector2d kCentre(3.0, 2.0);

World BoxRoom() {
  return LoadYamlWorld(std::string(ROOMEX_SOURCE_DIR) + "/data/worlds/box_room.yaml");
}

SensorOptions Noiseless() {
  SensorOptions s;
  s.range_noise_sigma_m = 0.0;
  return s;
}

// A spinning scanner with a single horizontal beam.
SensorOptions HorizontalRing(double sigma_m) {
  SensorOptions s;
  s.range_noise_sigma_m = sigma_m;
  s.beam_elevations_deg = {0.0};
  return s;
}

Eigen::Isometry3d PoseAt(const SensorOptions& s, double yaw_rad = 0.0) {
  Pose2 p;
  p.x_m = kCentre.x();
  p.y_m = kCentre.y();
  p.yaw_rad = yaw_rad;
  return SensorPoseAt(p, s);
}

// Horizontal distance from `o` along the world azimuth `az_rad` to box_room's inner faces.
double WallDistanceM(const Eigen::Vector2d& o, double az_rad) {
  const double c = std::cos(az_rad), s = std::sin(az_rad);
  double d = kInf;
  if (c > 1e-12) d = std::min(d, (kXMax - o.x()) / c);
  if (c < -1e-12) d = std::min(d, (kXMin - o.x()) / c);
  if (s > 1e-12) d = std::min(d, (kYMax - o.y()) / s);
  if (s < -1e-12) d = std::min(d, (kYMin - o.y()) / s);
  return d;
}

// Distance from a world point to the nearest of box_room's inner surfaces; large if the
// point is outside the inner box.
double SurfaceDistanceM(const Eigen::Vector3d& p) {
  const double tol = 1e-3;
  if (p.x() < kXMin - tol || p.x() > kXMax + tol || p.y() < kYMin - tol || p.y() > kYMax + tol ||
      p.z() < kZFloor - tol || p.z() > kZCeiling + tol)
    return kInf;
  return std::min({std::abs(p.x() - kXMin), std::abs(p.x() - kXMax), std::abs(p.y() - kYMin),
                   std::abs(p.y() - kYMax), std::abs(p.z() - kZFloor),
                   std::abs(p.z() - kZCeiling)});
}

std::vector<Eigen::Vector3d> WorldPoints(const Scan& scan) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(scan.points_sensor->size());
  for (const auto& q : scan.points_sensor->points)
    out.push_back(scan.T_world_sensor * Eigen::Vector3d(q.x, q.y, q.z));
  return out;
}

void ExpectAllOnSurfaces(const Scan& scan, const char* what) {
  int bad = 0;
  for (const Eigen::Vector3d& p : WorldPoints(scan)) {
    const double d = SurfaceDistanceM(p);
    if (d > 1e-3) {
      if (++bad <= 5)
        ADD_FAILURE() << what << ": point (" << p.transpose() << ") is " << d
                      << " m from every inner face";
    }
  }
  EXPECT_EQ(bad, 0) << what;
}

TEST(ScannerTest, CentreScanLiesOnWallsFloorAndCeiling) {
  const World world = BoxRoom();
  const SensorOptions s = Noiseless();
  Scanner scanner(world.mesh, s, 1);
  const Scan scan = scanner.Take(PoseAt(s), 3, 1.5);
  EXPECT_EQ(scan.id, 3);
  EXPECT_DOUBLE_EQ(scan.stamp_s, 1.5);
  ASSERT_TRUE(scan.points_sensor);
  // In a closed room every ray hits something beyond min_range (the floor is 1 m down,
  // the steepest beam is -60 deg: 1.15 m) and within 30 m.
  EXPECT_EQ(scan.points_sensor->size(), scanner.directions().size());
  EXPECT_EQ(scan.points_sensor->width, scan.points_sensor->size());
  EXPECT_EQ(scan.points_sensor->height, 1u);
  ExpectAllOnSurfaces(scan, "yaw 0");
  // All six surfaces are seen.
  int floor = 0, ceiling = 0, xlo = 0, xhi = 0, ylo = 0, yhi = 0;
  for (const Eigen::Vector3d& p : WorldPoints(scan)) {
    floor += std::abs(p.z() - kZFloor) < 1e-3;
    ceiling += std::abs(p.z() - kZCeiling) < 1e-3;
    xlo += std::abs(p.x() - kXMin) < 1e-3;
    xhi += std::abs(p.x() - kXMax) < 1e-3;
    ylo += std::abs(p.y() - kYMin) < 1e-3;
    yhi += std::abs(p.y() - kYMax) < 1e-3;
  }
  EXPECT_GT(floor, 0);
  EXPECT_GT(ceiling, 0);
  EXPECT_GT(xlo, 0);
  EXPECT_GT(xhi, 0);
  EXPECT_GT(ylo, 0);
  EXPECT_GT(yhi, 0);
}

TEST(ScannerTest, RayCountIsAzimuthsTimesElevations) {
  const World world = BoxRoom();
  SensorOptions s = Noiseless();  // 360 deg at 0.5 deg, -60..70 deg at 1 deg
  Scanner scanner(world.mesh, s, 1);
  EXPECT_EQ(s.Azimuths().size(), 720u);  // the 360 deg wrap is not repeated
  EXPECT_EQ(s.Elevations().size(), 131u);
  EXPECT_EQ(scanner.directions().size(), s.Azimuths().size() * s.Elevations().size());
  EXPECT_EQ(scanner.directions().size(), 720u * 131u);
  for (const Eigen::Vector3f& d : scanner.directions()) ASSERT_NEAR(d.norm(), 1.0f, 1e-5f);

  s.beam_elevations_deg = {-15.0, 0.0, 15.0};
  Scanner three(world.mesh, s, 1);
  EXPECT_EQ(three.directions().size(), 720u * 3u);
}

TEST(ScannerTest, HorizontalRangesEqualAnalyticWallDistance) {
  const World world = BoxRoom();
  const SensorOptions s = HorizontalRing(0.0);
  Scanner scanner(world.mesh, s, 1);
  const Scan scan = scanner.Take(PoseAt(s), 0, 0.0);
  ASSERT_EQ(scan.points_sensor->size(), 720u);
  const std::vector<double> az = s.Azimuths();
  for (std::size_t i = 0; i < az.size(); ++i) {
    const auto& q = scan.points_sensor->points[i];
    const Eigen::Vector3d p(q.x, q.y, q.z);
    EXPECT_NEAR(p.z(), 0.0, 1e-5) << "azimuth " << az[i];
    EXPECT_NEAR(std::atan2(p.y(), p.x()), std::remainder(az[i] * kDeg, 2 * kPi), 1e-4)
        << "azimuth " << az[i];
    EXPECT_NEAR(p.norm(), WallDistanceM(kCentre, az[i] * kDeg), 1e-4) << "azimuth " << az[i];
  }
  // Spot values: +x wall at 2.94 m, +y wall at 1.94 m, -x at 2.94 m, -y at 1.94 m.
  EXPECT_NEAR(WallDistanceM(kCentre, 0.0), 2.94, 1e-12);
  EXPECT_NEAR(WallDistanceM(kCentre, kPi / 2), 1.94, 1e-12);
}

TEST(ScannerTest, PointsBeyondMaxRangeAreDropped) {
  const World world = BoxRoom();
  SensorOptions s = Noiseless();
  Scanner full(world.mesh, s, 1);
  const std::size_t full_count = full.Take(PoseAt(s), 0, 0.0).points_sensor->size();

  s.max_range_m = 1.5;
  Scanner scanner(world.mesh, s, 1);
  const Scan scan = scanner.Take(PoseAt(s), 0, 0.0);
  EXPECT_LT(scan.points_sensor->size(), full_count);
  for (const auto& q : scan.points_sensor->points)
    ASSERT_LE(Eigen::Vector3f(q.x, q.y, q.z).norm(), 1.5f + 1e-5f);
  // Walls are >= 1.94 m away and the ceiling 1.6 m up, so only the floor (1 m down)
  // is within 1.5 m: beams with 1 / sin(-e) <= 1.5, i.e. e = -60 .. -42 deg (19 beams).
  EXPECT_EQ(scan.points_sensor->size(), 19u * 720u);
  ExpectAllOnSurfaces(scan, "max_range 1.5");
  for (const Eigen::Vector3d& p : WorldPoints(scan)) ASSERT_NEAR(p.z(), 0.0, 1e-3);
}

TEST(ScannerTest, RangeNoiseHasTheConfiguredSigma) {
  const World world = BoxRoom();
  const SensorOptions s = HorizontalRing(0.01);
  Scanner scanner(world.mesh, s, 42);
  const Scan scan = scanner.Take(PoseAt(s), 0, 0.0);
  ASSERT_EQ(scan.points_sensor->size(), 720u);
  double sum = 0.0, sum2 = 0.0;
  const double n = static_cast<double>(scan.points_sensor->size());
  for (const auto& q : scan.points_sensor->points) {
    const Eigen::Vector3d p(q.x, q.y, q.z);
    // Noise is along the ray: the point's own direction gives its true range.
    const double err = p.norm() - WallDistanceM(kCentre, std::atan2(p.y(), p.x()));
    sum += err;
    sum2 += err * err;
  }
  const double mean = sum / n;
  const double sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
  EXPECT_GT(sd, 0.007);
  EXPECT_LT(sd, 0.013);
  EXPECT_LT(std::abs(mean), 0.002);  // 720 samples: standard error 0.0004
}

TEST(ScannerTest, SameSeedSameScanDifferentSeedDiffers) {
  const World world = BoxRoom();
  const SensorOptions s = HorizontalRing(0.01);
  Scanner a(world.mesh, s, 7), b(world.mesh, s, 7), c(world.mesh, s, 8);
  const Scan sa = a.Take(PoseAt(s), 0, 0.0);
  const Scan sb = b.Take(PoseAt(s), 0, 0.0);
  const Scan sc = c.Take(PoseAt(s), 0, 0.0);
  ASSERT_EQ(sa.points_sensor->size(), sb.points_sensor->size());
  for (std::size_t i = 0; i < sa.points_sensor->size(); ++i) {
    const auto& p = sa.points_sensor->points[i];
    const auto& q = sb.points_sensor->points[i];
    ASSERT_EQ(p.x, q.x) << i;
    ASSERT_EQ(p.y, q.y) << i;
    ASSERT_EQ(p.z, q.z) << i;
  }
  ASSERT_EQ(sa.points_sensor->size(), sc.points_sensor->size());
  int differ = 0;
  for (std::size_t i = 0; i < sa.points_sensor->size(); ++i) {
    const auto& p = sa.points_sensor->points[i];
    const auto& q = sc.points_sensor->points[i];
    differ += (p.x != q.x || p.y != q.y || p.z != q.z);
  }
  EXPECT_GT(differ, 600);  // nearly every range differs
  // The generator advances: a second scan from the same scanner is not the first.
  const Scan sa2 = a.Take(PoseAt(s), 1, 1.0);
  int differ2 = 0;
  for (std::size_t i = 0; i < sa.points_sensor->size(); ++i)
    differ2 += sa.points_sensor->points[i].x != sa2.points_sensor->points[i].x;
  EXPECT_GT(differ2, 600);
}

TEST(ScannerTest, PanTiltPatternCoversItsFieldOfView) {
  const World world = BoxRoom();
  SensorOptions s = Noiseless();
  s.model = SensorOptions::Model::kPanTilt;
  s.azimuth_min_deg = -135.0;
  s.azimuth_max_deg = 135.0;
  s.azimuth_step_deg = 0.5;
  s.elevation_min_deg = -40.0;
  s.elevation_max_deg = 40.0;
  s.elevation_step_deg = 2.0;
  Scanner scanner(world.mesh, s, 1);
  const std::vector<double> az = s.Azimuths(), tilt = s.Elevations();
  ASSERT_EQ(az.size(), 541u);  // 270 deg / 0.5 + 1: not a full turn, both ends kept
  ASSERT_EQ(tilt.size(), 41u);
  ASSERT_EQ(scanner.directions().size(), az.size() * tilt.size());

  // Directions: tilt-major, (cos t cos a, sin a, sin t cos a).
  for (std::size_t it = 0; it < tilt.size(); ++it)
    for (std::size_t ia = 0; ia < az.size(); ++ia) {
      const Eigen::Vector3d d = scanner.directions()[it * az.size() + ia].cast<double>();
      const double ca = std::cos(az[ia] * kDeg), sa = std::sin(az[ia] * kDeg);
      const double ct = std::cos(tilt[it] * kDeg), st = std::sin(tilt[it] * kDeg);
      ASSERT_NEAR((d - Eigen::Vector3d(ct * ca, sa, st * ca)).norm(), 0.0, 1e-6);
      ASSERT_NEAR(d.norm(), 1.0, 1e-6);
    }

  const Scan scan = scanner.Take(PoseAt(s), 0, 0.0);
  EXPECT_EQ(scan.points_sensor->size(), scanner.directions().size());
  ExpectAllOnSurfaces(scan, "pan-tilt");
  const double eps = 1e-4;
  double ring_min = kInf, ring_max = -kInf;
  int ring = 0;
  for (const auto& q : scan.points_sensor->points) {
    const double a = std::atan2(q.y, q.x);
    EXPECT_LE(std::abs(a), 135.0 * kDeg + eps);
    if (std::abs(q.z) < 1e-5) {  // the tilt-0 ring (and the +-90 deg rays of any tilt)
      ring_min = std::min(ring_min, a);
      ring_max = std::max(ring_max, a);
    }
  }
  // The tilt-0 ring alone spans 270 deg.
  for (std::size_t ia = 0; ia < az.size(); ++ia) {
    const std::size_t i = (tilt.size() / 2) * az.size() + ia;  // tilt index 20 = 0 deg
    ASSERT_NEAR(tilt[tilt.size() / 2], 0.0, 1e-12);
    const auto& q = scan.points_sensor->points[i];
    EXPECT_NEAR(q.z, 0.0f, 1e-5f);
    EXPECT_NEAR(Eigen::Vector3f(q.x, q.y, q.z).norm(), WallDistanceM(kCentre, az[ia] * kDeg), 1e-4);
    ++ring;
  }
  EXPECT_EQ(ring, 541);
  EXPECT_NEAR(ring_min, -135.0 * kDeg, 1e-4);
  EXPECT_NEAR(ring_max, 135.0 * kDeg, 1e-4);
  EXPECT_NEAR((ring_max - ring_min) / kDeg, 270.0, 1e-3);
}

TEST(ScannerTest, SensorPoseRotatesThePoints) {
  const World world = BoxRoom();
  const SensorOptions s = Noiseless();
  const Eigen::Isometry3d T0 = PoseAt(s, 0.0), T90 = PoseAt(s, kPi / 2);
  EXPECT_NEAR((T90.translation() - Eigen::Vector3d(3.0, 2.0, s.mount_height_m)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((T90.rotation() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0,
              1e-12);
  EXPECT_NEAR((T90.rotation() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 0.0,
              1e-12);

  Scanner scanner(world.mesh, s, 1);
  const Scan s0 = scanner.Take(T0, 0, 0.0);
  const Scan s90 = scanner.Take(T90, 1, 1.0);
  EXPECT_EQ(s0.points_sensor->size(), s90.points_sensor->size());
  ExpectAllOnSurfaces(s0, "yaw 0");
  ExpectAllOnSurfaces(s90, "yaw 90");

  // Horizontal ring: sensor azimuth a at yaw 90 sees the wall at world azimuth a + 90,
  // so the sensor-frame points differ but the world-frame point sets are the same.
  const SensorOptions r = HorizontalRing(0.0);
  Scanner ring(world.mesh, r, 1);
  const Scan r0 = ring.Take(PoseAt(r, 0.0), 0, 0.0);
  const Scan r90 = ring.Take(PoseAt(r, kPi / 2), 1, 0.0);
  ASSERT_EQ(r0.points_sensor->size(), 720u);
  ASSERT_EQ(r90.points_sensor->size(), 720u);
  const std::vector<double> az = r.Azimuths();
  for (std::size_t i = 0; i < az.size(); ++i) {
    const auto& q = r90.points_sensor->points[i];
    EXPECT_NEAR(Eigen::Vector3f(q.x, q.y, q.z).norm(),
                WallDistanceM(kCentre, az[i] * kDeg + kPi / 2), 1e-4)
        << "azimuth " << az[i];
  }
  EXPECT_GT(std::abs(r0.points_sensor->points[0].x - r90.points_sensor->points[0].x), 0.5f);
  const std::vector<Eigen::Vector3d> w0 = WorldPoints(r0), w90 = WorldPoints(r90);
  for (const Eigen::Vector3d& p : w90) {
    double best = kInf;
    for (const Eigen::Vector3d& q : w0) best = std::min(best, (p - q).norm());
    ASSERT_LT(best, 1e-4) << "world point " << p.transpose() << " of the yaw-90 ring";
  }
}

TEST(ScannerTest, EmptyMeshThrows) {
  const TriangleMesh empty;
  EXPECT_THROW(Scanner(empty, SensorOptions(), 1), std::runtime_error);
  // A bad sensor is rejected too.
  SensorOptions bad;
  bad.max_range_m = 0.1;  // < min_range_m
  EXPECT_THROW(Scanner(BoxRoom().mesh, bad, 1), std::invalid_argument);
}

TEST(ScannerTest, CastReturnsTheKnownDistance) {
  const World world = BoxRoom();
  Scanner scanner(world.mesh, SensorOptions(), 1);
  const Eigen::Vector3d o(3.0, 2.0, 1.0);
  EXPECT_NEAR(scanner.CastM(o, Eigen::Vector3d::UnitX(), 30.0), 2.94, 1e-5);
  EXPECT_NEAR(scanner.CastM(o, -Eigen::Vector3d::UnitX(), 30.0), 2.94, 1e-5);
  EXPECT_NEAR(scanner.CastM(o, Eigen::Vector3d::UnitY(), 30.0), 1.94, 1e-5);
  EXPECT_NEAR(scanner.CastM(o, -Eigen::Vector3d::UnitZ(), 30.0), 1.0, 1e-5);
  EXPECT_NEAR(scanner.CastM(o, Eigen::Vector3d::UnitZ(), 30.0), 1.6, 1e-5);
  // Diagonal: the +y face (1.94 m away in y) comes before the +x face.
  EXPECT_NEAR(scanner.CastM(o, Eigen::Vector3d(1, 1, 0).normalized(), 30.0), 1.94 * std::sqrt(2.0),
              1e-5);
  // Beyond max_m: no hit.
  EXPECT_EQ(scanner.CastM(o, Eigen::Vector3d::UnitX(), 2.0), kInf);
  // From outside the building, looking away from it: nothing.
  EXPECT_EQ(scanner.CastM(Eigen::Vector3d(20, 2, 1), Eigen::Vector3d::UnitX(), 100.0), kInf);
  // From outside looking in: the outer face of the +x wall at 6.06.
  EXPECT_NEAR(scanner.CastM(Eigen::Vector3d(20, 2, 1), -Eigen::Vector3d::UnitX(), 100.0),
              20.0 - 6.06, 1e-4);
}

}  // namespace
}  // namespace roomex::sim

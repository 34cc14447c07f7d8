// Known-answer tests for surface coverage: area-proportional, seeded sampling; buried
// faces dropped exactly where the probe point lies inside a box; the scorer agrees with
// a brute-force nearest-point search at every tolerance, in any batching and across
// merged copies; a box room scanned from its centre is covered except the shadow of a
// box, sample by sample; the oracle over two rooms and a closed room scans only from
// reachable free space and beats one scan; the figure is written with the expected size.
#include "sim/coverage.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/robot.h"
#include "sim/room_score.h"
#include "sim/scanner.h"
#include "sim/world.h"
#include "stages/plan.h"
#include "stages/sensor.h"
#include "stages/types.h"

namespace roomex::sim {
namespace {

using Box = Eigen::AlignedBox3d;

// Two triangles at different heights: areas 0.5 m^2 (z = 0) and 2.0 m^2 (z = 1).
TriangleMesh TwoTriangles() {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {2, 0, 1}, {0, 2, 1}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  return m;
}

TriangleMesh BoxMesh(const Box& b) {
  TriangleMesh m;
  m.AddBox(b.center(), b.sizes(), 0.0);
  return m;
}

bool StrictlyInside(const Box& b, const Eigen::Vector3d& p) {
  return (p.array() > b.min().array()).all() && (p.array() < b.max().array()).all();
}

// Every sample's distance to the nearest of `points` not more than `behind_m` behind
// its face (on a solid), by brute force.
std::vector<double> BruteForceDistances(const SurfaceSamples& s,
                                        const std::vector<Eigen::Vector3f>& points,
                                        double behind_m) {
  std::vector<double> d(s.size(), std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < s.size(); ++i)
    for (const Eigen::Vector3f& p : points) {
      const Eigen::Vector3d v = (p - s.points[i]).cast<double>();
      if (s.on_solid[i] && v.dot(s.normals[i].cast<double>()) < -behind_m) continue;
      d[i] = std::min(d[i], v.norm());
    }
  return d;
}

World BoxRoom() {
  return LoadYamlWorld(std::string(ROOMEX_SOURCE_DIR) + "/data/worlds/box_room.yaml");
}

// A spinning scanner that sees the whole sphere except the poles, 0.5 deg both ways.
SensorOptions FullSphereSensor() {
  SensorOptions s;
  s.elevation_min_deg = -89.5;
  s.elevation_max_deg = 89.5;
  s.elevation_step_deg = 0.5;
  s.azimuth_step_deg = 0.5;
  return s;
}

std::vector<Eigen::Vector3f> WorldPoints(const Scan& scan) {
  std::vector<Eigen::Vector3f> out;
  const Eigen::Isometry3f T = scan.T_world_sensor.cast<float>();
  for (const auto& q : scan.points_sensor->points) out.push_back(T * Eigen::Vector3f(q.x, q.y, q.z));
  return out;
}

// One scan from the world's start with FullSphereSensor, in the world frame.
std::vector<Eigen::Vector3f> FullScanFromStart(const World& world, unsigned seed) {
  const SensorOptions sensor = FullSphereSensor();
  Scanner scanner(world.mesh, sensor, seed);
  return WorldPoints(scanner.Take(SensorPoseAt(world.start, sensor), 0, 0.0));
}

// Slab test: does the open segment a-b pass through the box?
bool SegmentHitsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Box& box) {
  double t0 = 0.0, t1 = 1.0;
  const Eigen::Vector3d d = b - a;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (a[k] <= box.min()[k] || a[k] >= box.max()[k]) return false;
      continue;
    }
    double u = (box.min()[k] - a[k]) / d[k], v = (box.max()[k] - a[k]) / d[k];
    if (u > v) std::swap(u, v);
    t0 = std::max(t0, u);
    t1 = std::min(t1, v);
    if (t0 >= t1) return false;
  }
  return true;
}

// --- Sampling -----------------------------------------------------------------------------

TEST(SampleSurfacesTest, CountsAreProportionalToAreaAndSamplesLieOnTheirTriangle) {
  CoverageOptions o;
  o.samples_per_m2 = 1001.0;  // 500.5 and 2002 expected
  const SurfaceSamples s = SampleSurfaces(TwoTriangles(), o);
  EXPECT_NEAR(s.area_m2, 2.5, 1e-9);
  std::size_t n0 = 0, n1 = 0;
  Eigen::Vector3d mean1 = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3f& p = s.points[i];
    const double scale = s.triangles[i] == 0 ? 1.0 : 2.0;
    EXPECT_NEAR(p.z(), s.triangles[i] == 0 ? 0.0 : 1.0, 1e-6);
    EXPECT_GE(p.x(), -1e-6);
    EXPECT_GE(p.y(), -1e-6);
    EXPECT_LE(p.x() + p.y(), scale + 1e-5);
    EXPECT_NEAR(std::abs(s.normals[i].z()), 1.0, 1e-6);
    if (s.triangles[i] == 0) {
      ++n0;
    } else {
      ++n1;
      mean1 += p.cast<double>();
    }
  }
  EXPECT_TRUE(n0 == 500 || n0 == 501) << n0;
  EXPECT_EQ(n1, 2002u);
  // Uniform over the triangle: the mean is its centroid (2/3, 2/3, 1).
  mean1 /= static_cast<double>(n1);
  EXPECT_NEAR(mean1.x(), 2.0 / 3.0, 0.04);
  EXPECT_NEAR(mean1.y(), 2.0 / 3.0, 0.04);
  EXPECT_EQ(s.buried_samples, 0u);
}

TEST(SampleSurfacesTest, SameSeedSameSamplesOtherSeedOtherSamples) {
  CoverageOptions o;
  const SurfaceSamples a = SampleSurfaces(TwoTriangles(), o);
  const SurfaceSamples b = SampleSurfaces(TwoTriangles(), o);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.points[i], b.points[i]);
  o.seed = 2;
  const SurfaceSamples c = SampleSurfaces(TwoTriangles(), o);
  std::size_t same = 0;
  for (std::size_t i = 0; i < std::min(a.size(), c.size()); ++i) same += a.points[i] == c.points[i];
  EXPECT_LT(same, a.size() / 10);
}

// A floor slab, a box standing on it and a second box overlapping the first: a sample
// is kept exactly when the point 2 mm in front of it lies in none of the three boxes.
// The draws do not depend on burial, so the kept samples are a subset of the samples
// drawn with drop_buried off, and that subset is known.
TEST(SampleSurfacesTest, DropsExactlyTheSamplesFlushAgainstOrInsideAnotherBox) {
  const std::vector<Box> boxes = {Box(Eigen::Vector3d(-2, -2, -0.1), Eigen::Vector3d(2, 2, 0)),
                                  Box(Eigen::Vector3d(-0.25, -0.25, 0), Eigen::Vector3d(0.25, 0.25, 0.5)),
                                  Box(Eigen::Vector3d(0.1, -0.1, 0), Eigen::Vector3d(0.6, 0.1, 0.3))};
  TriangleMesh mesh;
  for (const Box& b : boxes) mesh.Append(BoxMesh(b));
  // The second box wound inside out: burial and the normal must not depend on winding.
  for (std::size_t t = 12; t < 24; ++t) std::swap(mesh.triangles[t][1], mesh.triangles[t][2]);

  CoverageOptions o;
  o.drop_buried = false;
  const SurfaceSamples all = SampleSurfaces(mesh, o);
  o.drop_buried = true;
  const SurfaceSamples kept = SampleSurfaces(mesh, o);

  std::vector<Eigen::Vector3f> expected;
  for (std::size_t i = 0; i < all.size(); ++i) {
    // The outward normal of a sample from its box's geometry.
    const std::size_t b = all.triangles[i] / 12;
    const Eigen::Vector3d p = all.points[i].cast<double>();
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    double best = 1e9;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(p[k] - boxes[b].min()[k]) < best) best = std::abs(p[k] - boxes[b].min()[k]), n = -Eigen::Vector3d::Unit(k);
      if (std::abs(p[k] - boxes[b].max()[k]) < best) best = std::abs(p[k] - boxes[b].max()[k]), n = Eigen::Vector3d::Unit(k);
    }
    const Eigen::Vector3d probe = p + 0.002 * n;
    bool buried = false;
    for (const Box& box : boxes) buried |= StrictlyInside(box, probe);
    if (!buried) expected.push_back(all.points[i]);
  }
  ASSERT_EQ(kept.size(), expected.size());
  for (std::size_t i = 0; i < kept.size(); ++i) ASSERT_EQ(kept.points[i], expected[i]) << i;
  EXPECT_EQ(kept.buried_samples, all.size() - kept.size());
  // Buried: slab under box 1 (0.25 m^2) and box 1's bottom (0.25), box 2's bottom (0.1),
  // box 1's +x face inside box 2 (0.2 x 0.3 = 0.06) and box 2 inside box 1: its -x face
  // (0.06) and parts of its sides, top and bottom within x <= 0.25 (bottom counted):
  // sides 2 x 0.15 x 0.3 = 0.09, top 0.15 x 0.2 = 0.03; slab under box 2 outside box 1:
  // 0.35 x 0.2 = 0.07.
  const double buried_m2 = 0.25 + 0.25 + 0.1 + 0.06 + 0.06 + 0.09 + 0.03 + 0.07;
  EXPECT_NEAR(kept.buried_area_m2, buried_m2, 0.06);
  // Normals point out of their box, also for the inside-out one.
  for (std::size_t i = 0; i < kept.size(); ++i) {
    const std::size_t b = kept.triangles[i] / 12;
    const Eigen::Vector3d out = kept.points[i].cast<double>() - boxes[b].center();
    EXPECT_GT(out.dot(kept.normals[i].cast<double>()), 0.0) << i;
  }
}

// box_room's four wall boxes overlap at the corners and share corner vertices. Buried:
// the wall bottoms on the floor slab and tops under the ceiling slab (2 x 2.4576 m^2),
// the slabs' faces under and over the walls (2 x 2.4 m^2) and, at each corner, the inner
// sides of both walls inside the other wall (8 x 0.12 x 2.6 m^2): 12.21 m^2.
TEST(SampleSurfacesTest, BoxRoomWallBottomsTopsAndCornerOverlapsAreBuried) {
  const CoverageOptions o;
  const SurfaceSamples s = SampleSurfaces(BoxRoom().mesh, o);
  EXPECT_NEAR(s.buried_area_m2, 12.21, 0.3);
  std::size_t bottoms = 0, tops = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3f& p = s.points[i];
    bottoms += std::abs(p.z()) < 1e-4f && s.normals[i].z() < -0.5f;
    tops += std::abs(p.z() - 2.6f) < 1e-4f && s.normals[i].z() > 0.5f;
  }
  EXPECT_EQ(bottoms, 0u);
  EXPECT_EQ(tops, 0u);
}

TEST(SampleSurfacesTest, RejectsBadOptionsAndBadMeshes) {
  CoverageOptions o;
  o.samples_per_m2 = -1.0;
  try {
    SampleSurfaces(TwoTriangles(), o);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("samples_per_m2"), std::string::npos) << e.what();
  }
  o = CoverageOptions();
  o.curve_tolerances_m = {0.02, 0.0};
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  o = CoverageOptions();
  o.samples_per_m2 = 1e6;
  TriangleMesh big = BoxMesh(Box(Eigen::Vector3d::Zero(), Eigen::Vector3d(100, 100, 10)));
  EXPECT_THROW(SampleSurfaces(big, o), std::invalid_argument);  // over 1e8 samples
  TriangleMesh bad = TwoTriangles();
  bad.triangles.push_back({0, 1, 99});
  try {
    SampleSurfaces(bad, CoverageOptions());
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("triangle 2"), std::string::npos) << e.what();
  }
  // Degenerate and non-finite triangles give no samples but no failure either.
  TriangleMesh odd = TwoTriangles();
  odd.vertices.push_back({std::nanf(""), 0, 0});
  odd.triangles.push_back({0, 1, 6});
  odd.triangles.push_back({0, 0, 1});
  const SurfaceSamples s = SampleSurfaces(odd, CoverageOptions());
  for (std::uint32_t t : s.triangles) EXPECT_LT(t, 2u);
}

// --- Scorer -------------------------------------------------------------------------------

TEST(CoverageScorerTest, PointsJustAboveThePlaneGiveAStepInTheCurve) {
  TriangleMesh plane;
  plane.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  plane.triangles = {{0, 1, 2}, {0, 2, 3}};
  const CoverageOptions o;
  const SurfaceSamples s = SampleSurfaces(plane, o);
  ASSERT_GT(s.size(), 300u);
  // Every point 0.03 m above a sample: each sample is 0.03 m from its own point and
  // farther from all others, so it is covered at 0.04 m but not at 0.02 m.
  std::vector<Eigen::Vector3f> points;
  for (const auto& p : s.points) points.push_back(p + Eigen::Vector3f(0, 0, 0.03f));
  CoverageScorer scorer(s, o);
  scorer.AddPoints(points);
  const auto curve = scorer.Curve();
  ASSERT_EQ(curve.size(), 4u);
  EXPECT_DOUBLE_EQ(curve[0].first, 0.02);
  EXPECT_DOUBLE_EQ(curve[0].second, 0.0);
  EXPECT_DOUBLE_EQ(curve[1].second, 1.0);
  EXPECT_DOUBLE_EQ(curve[3].second, 1.0);
  EXPECT_DOUBLE_EQ(scorer.Coverage(), 1.0);
  EXPECT_DOUBLE_EQ(scorer.CoverageAt(0.025), 0.0);
  EXPECT_DOUBLE_EQ(scorer.CoverageAt(0.035), 1.0);
  EXPECT_THROW(scorer.CoverageAt(0.01), std::invalid_argument);
  EXPECT_THROW(scorer.CoverageAt(0.5), std::invalid_argument);
}

TEST(CoverageScorerTest, AgreesWithBruteForceInAnyBatchingAndAcrossMergedCopies) {
  CoverageOptions o;
  o.samples_per_m2 = 300.0;
  o.curve_tolerances_m = {0.02, 0.04, 0.1, 0.2, 0.3};
  // Two closed boxes, one turned by 30 degrees, and an open, two-sided slanted triangle.
  TriangleMesh mesh = BoxMesh(Box(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1.0, 0.7, 0.5)));
  mesh.AddBox(Eigen::Vector3d(1.4, -0.2, 0.6), Eigen::Vector3d(0.4, 0.6, 1.2), 30.0 * kPi / 180.0);
  TriangleMesh slanted;
  slanted.vertices = {{-0.5f, 1.0f, 0.0f}, {1.0f, 1.2f, 0.3f}, {0.2f, 1.1f, 1.4f}};
  slanted.triangles = {{0, 1, 2}};
  mesh.Append(slanted);
  const SurfaceSamples s = SampleSurfaces(mesh, o);
  ASSERT_GT(s.size(), 1000u);
  // Points scattered around the boxes: most near a surface, some far.
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> pick(0, s.size() - 1);
  std::normal_distribution<float> jitter(0.0f, 0.08f);
  std::uniform_real_distribution<float> far(-3.0f, 5.0f);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 1500; ++i) {
    const Eigen::Vector3f& q = s.points[pick(rng)];
    points.push_back(q + Eigen::Vector3f(jitter(rng), jitter(rng), jitter(rng)));
  }
  for (int i = 0; i < 300; ++i) points.push_back({far(rng), far(rng), far(rng)});
  std::size_t two_sided = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(s.on_solid[i] == 0, s.triangles[i] == 24) << i;
    two_sided += s.on_solid[i] == 0;
  }
  EXPECT_GT(two_sided, 100u);
  // Distances with the behind rule a hair stricter and looser, to skip the few samples
  // whose answer float rounding may flip.
  constexpr double kHair = 1e-5;
  const std::vector<double> strict = BruteForceDistances(s, points, o.behind_m - kHair);
  const std::vector<double> loose = BruteForceDistances(s, points, o.behind_m + kHair);

  CoverageScorer whole(s, o);
  whole.AddPoints(points);
  CoverageScorer first_half(s, o), second_half(s, o);
  CoverageScorer batched(s, o);
  std::vector<Eigen::Vector3f> reversed(points.rbegin(), points.rend());
  for (std::size_t i = 0; i < reversed.size(); i += 97) {
    const std::vector<Eigen::Vector3f> batch(reversed.begin() + i,
                                             reversed.begin() + std::min(reversed.size(), i + 97));
    batched.AddPoints(batch);
    (i % 2 ? first_half : second_half).AddPoints(batch);
  }
  first_half.MergeFrom(second_half);
  EXPECT_EQ(whole.points_added(), points.size());

  std::size_t all_covered = 0, all_missed = 0;
  for (double t : o.curve_tolerances_m) {
    std::size_t covered = 0, missed = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      covered += strict[i] <= t - kHair;
      missed += loose[i] > t + kHair;
    }
    EXPECT_GT(covered + missed, s.size() * 99 / 100);  // few are too close to call
    all_covered += covered;
    all_missed += missed;
    for (const CoverageScorer* sc : {&whole, &batched, &first_half}) {
      const std::vector<std::uint8_t> cov = sc->CoveredAt(t);
      ASSERT_EQ(cov.size(), s.size());
      for (std::size_t i = 0; i < s.size(); ++i) {
        if (strict[i] <= t - kHair) {
          ASSERT_EQ(cov[i], 1) << "tolerance " << t << " sample " << i;
        }
        if (loose[i] > t + kHair) {
          ASSERT_EQ(cov[i], 0) << "tolerance " << t << " sample " << i;
        }
      }
      const double c = sc->CoverageAt(t) * s.size();
      EXPECT_GE(c, covered - 0.5);
      EXPECT_LE(c, s.size() - missed + 0.5);
    }
  }
  EXPECT_GT(all_covered, s.size());  // both answers are well represented
  EXPECT_GT(all_missed, s.size());
  // A scorer of other samples, or of other options, cannot be merged.
  CoverageScorer other(SampleSurfaces(TwoTriangles(), o), o);
  EXPECT_THROW(whole.MergeFrom(other), std::invalid_argument);
  CoverageOptions wider = o;
  wider.behind_m = 0.5;
  CoverageScorer other_options(s, wider);
  EXPECT_THROW(whole.MergeFrom(other_options), std::invalid_argument);
}

TEST(CoverageScorerTest, PointsFarFromEverySurfaceCoverNothing) {
  const World world = BoxRoom();
  const CoverageOptions o;
  const SurfaceSamples s = SampleSurfaces(world.mesh, o);
  CoverageScorer scorer(s, o);
  // A cube of points around the room's centre: at least 0.8 m from every surface.
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j)
      for (int k = 0; k <= 20; ++k)
        points.push_back({2.5f + 0.05f * i, 1.5f + 0.05f * j, 0.8f + 0.05f * k});
  points.push_back({std::nanf(""), 0, 0});
  points.push_back({std::numeric_limits<float>::infinity(), 1, 1});
  points.push_back({1e30f, -1e30f, 1e30f});
  scorer.AddPoints(points);
  EXPECT_EQ(scorer.points_added(), points.size() - 2);
  EXPECT_EQ(scorer.Coverage(), 0.0);
  for (const auto& [t, c] : scorer.Curve()) EXPECT_EQ(c, 0.0) << t;
}

// box_room (inner faces x 0.06-5.94, y 0.06-3.94, z 0-2.6) scanned from its centre by
// a scanner that sees all but the poles: every inner surface sample is covered at 0.1 m,
// no sample outside the room is, not even the underside of the 0.1 m floor slab or the
// outside of the 0.12 m walls (the points lie behind those faces).
TEST(CoverageScorerTest, BoxRoomScannedFromItsCentreIsCoveredInsideOnly) {
  const World world = BoxRoom();
  const CoverageOptions o;
  const SurfaceSamples s = SampleSurfaces(world.mesh, o);
  CoverageScorer scorer(s, o);
  Cloud cloud;
  for (const auto& p : FullScanFromStart(world, 3)) cloud.push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  scorer.AddPoints(cloud);
  const std::vector<std::uint8_t> cov = scorer.CoveredAt(0.1);
  const Box inner(Eigen::Vector3d(0.06 - 1e-3, 0.06 - 1e-3, -1e-3),
                  Eigen::Vector3d(5.94 + 1e-3, 3.94 + 1e-3, 2.6 + 1e-3));
  std::size_t in = 0, in_covered = 0, out = 0, out_covered = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3d p = s.points[i].cast<double>();
    // Inner faces: in the inner box, normal pointing into the room.
    const bool inner_face = inner.contains(p) &&
                            (inner.center() - p).dot(s.normals[i].cast<double>()) > 0;
    (inner_face ? in : out) += 1;
    (inner_face ? in_covered : out_covered) += cov[i];
  }
  // Floor 5.88 x 3.88, the same ceiling, walls 2 x (5.88 + 3.88) x 2.6: 96.4 m^2.
  EXPECT_NEAR(in / o.samples_per_m2, 96.4, 2.0);
  EXPECT_GE(in_covered, in - in / 1000) << in_covered << " of " << in;
  EXPECT_EQ(out_covered, 0u);
  EXPECT_GT(out / o.samples_per_m2, 96.4);  // slabs and outer wall faces
  // Without the rule that points behind a solid's face do not cover it, the floor's
  // points would cover the slab's underside 0.1 m below.
  CoverageOptions no_rule = o;
  no_rule.behind_m = 5.0;
  CoverageScorer naive(s, no_rule);
  naive.AddPoints(cloud);
  const std::vector<std::uint8_t> naive_cov = naive.CoveredAt(0.1);
  std::size_t underside = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    underside += naive_cov[i] && std::abs(s.points[i].z() + 0.1f) < 1e-4f;
  EXPECT_GT(underside, 1000u);
}

// The same room with a 1 x 1 x 0.5 m box at (4, 2) in front of the scanner at (3, 2, 1):
// a floor sample is visible when its line of sight to the scanner misses the box. Deep
// in the shadow (no visible floor within 0.12 m, walls farther than that) samples are
// missed at 0.1 m, well in the light (all floor within 0.12 m visible) they are covered,
// and the covered share of the floor is the visible share (83%) plus the blur of the
// tolerance along the shadow's edges.
TEST(CoverageScorerTest, TableShadowOnTheFloorIsMissedExactly) {
  World world = BoxRoom();
  const Box box(Eigen::Vector3d(3.5, 1.5, 0.0), Eigen::Vector3d(4.5, 2.5, 0.5));
  world.mesh.AddBox(box.center(), box.sizes(), 0.0);
  const CoverageOptions o;
  const SurfaceSamples s = SampleSurfaces(world.mesh, o);
  CoverageScorer scorer(s, o);
  scorer.AddPoints(FullScanFromStart(world, 5));
  const std::vector<std::uint8_t> cov = scorer.CoveredAt(0.1);
  const Eigen::Vector3d eye(3.0, 2.0, FullSphereSensor().mount_height_m);
  auto visible = [&](double x, double y) {
    return !SegmentHitsBox(Eigen::Vector3d(x, y, 0.0), eye, box);
  };
  std::size_t floor = 0, floor_visible = 0, floor_covered = 0, deep = 0, light = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3f& p = s.points[i];
    if (std::abs(p.z()) > 1e-4 || s.normals[i].z() < 0.5 || p.x() < 0.06 || p.x() > 5.94 ||
        p.y() < 0.06 || p.y() > 3.94)
      continue;  // the room's floor only (the box's footprint is buried, not sampled)
    ++floor;
    const bool vis = visible(p.x(), p.y());
    floor_visible += vis;
    floor_covered += cov[i];
    int around = 0;
    constexpr int kAround = 16;
    for (int k = 0; k < kAround; ++k) {
      const double a = 2.0 * kPi * k / kAround;
      around += visible(p.x() + 0.12 * std::cos(a), p.y() + 0.12 * std::sin(a));
    }
    const bool near_wall = p.x() < 0.18 || p.x() > 5.82 || p.y() < 0.18 || p.y() > 3.82;
    if (!vis && around == 0 && !near_wall) {
      ++deep;
      EXPECT_EQ(cov[i], 0) << "shadowed sample " << p.transpose() << " covered";
    }
    if (vis && around == kAround) {
      ++light;
      EXPECT_EQ(cov[i], 1) << "visible sample " << p.transpose() << " missed";
    }
  }
  // The shadow is about 3.7 m^2 of the 21.8 m^2 of floor around the box.
  EXPECT_GT(deep, 500u);
  EXPECT_GT(light, floor * 3 / 4);
  const double visible_share = static_cast<double>(floor_visible) / floor;
  EXPECT_NEAR(visible_share, 0.83, 0.02);
  const double covered_share = static_cast<double>(floor_covered) / floor;
  EXPECT_GE(covered_share, visible_share - 0.005);
  EXPECT_LE(covered_share, visible_share + 0.04);
}

// --- Oracle -------------------------------------------------------------------------------

// Room A (x 0-5) and room B (x 5-9) joined by a door, a closed room C (x 9-12) with no
// door, a crate in A; the robot starts in A.
World ThreeRooms() {
  const std::string path = ::testing::TempDir() + "/coverage_three_rooms.yaml";
  std::ofstream(path) << "name: three_rooms\n"
                         "start: [2.0, 2.0, 0.0]\n"
                         "walls:\n"
                         "  - points: [[0, 0], [12, 0], [12, 4], [0, 4]]\n"
                         "    closed: true\n"
                         "  - points: [[5, 0], [5, 4]]\n"
                         "  - points: [[9, 0], [9, 4]]\n"
                         "doors:\n"
                         "  - {center: [5.0, 2.0], width_m: 1.0}\n"
                         "furniture:\n"
                         "  - {type: box, center: [3.5, 3.0], size: [1.0, 1.0, 0.8]}\n";
  return LoadYamlWorld(path);
}

SensorOptions CoarseSensor() {
  SensorOptions s;
  s.azimuth_step_deg = 1.0;
  s.elevation_step_deg = 2.0;
  return s;
}

TEST(CoverageOracleTest, ScansOnlyFromReachableFreeSpaceAndBeatsOneScan) {
  const World world = ThreeRooms();
  CoverageOptions co;
  co.samples_per_m2 = 100.0;
  const SurfaceSamples s = SampleSurfaces(world.mesh, co);
  const SensorOptions sensor = CoarseSensor();
  const RobotOptions ro;
  OracleOptions oo;
  oo.threads = 2;
  int calls = 0, last = 0;
  const OracleResult oracle = ComputeOracle(world, sensor, ro, s, co, oo, [&](int done, int total) {
    ++calls;
    EXPECT_EQ(done, last + 1);
    last = done;
    EXPECT_LE(done, total);
  });
  ASSERT_EQ(oracle.status, OracleStatus::kOk);
  ASSERT_GT(oracle.positions_xy.size(), 10u);
  EXPECT_EQ(calls, oracle.scans);
  EXPECT_EQ(oracle.scans, static_cast<int>(oracle.positions_xy.size()));
  EXPECT_EQ(oracle.covered.size(), s.size());

  // Every position is free for the robot and reachable from the start; none is in the
  // closed room, none in the crate or within the robot's radius of it or of a wall.
  const Robot robot(world, ro);
  PlanOptions po;
  po.start_snap_m = 0.5;
  const DistanceField field(robot.collision_grid(), world.start.xy(), po);
  bool in_b = false;
  for (const Vec2& p : oracle.positions_xy) {
    EXPECT_TRUE(robot.collision_grid().Traversable(robot.collision_grid().ToCell(p))) << p.transpose();
    EXPECT_TRUE(std::isfinite(field.DistanceM(p))) << p.transpose();
    EXPECT_LT(p.x(), 9.0 - 0.06 - ro.radius_m + 0.05) << p.transpose();
    EXPECT_GT(p.x(), 0.06 + ro.radius_m - 0.05);
    EXPECT_GT(p.y(), 0.06 + ro.radius_m - 0.05);
    EXPECT_LT(p.y(), 3.94 - ro.radius_m + 0.05);
    const bool near_crate = p.x() > 3.0 - ro.radius_m + 0.05 && p.x() < 4.0 + ro.radius_m - 0.05 &&
                            p.y() > 2.5 - ro.radius_m + 0.05;
    EXPECT_FALSE(near_crate) << p.transpose();
    in_b |= p.x() > 5.2;
  }
  EXPECT_TRUE(in_b);

  // Nothing of the closed room's inside is covered; the floor of room B is.
  std::size_t c_cov = 0, b_floor = 0, b_cov = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3f& p = s.points[i];
    if (p.x() > 9.06 && p.x() < 11.94 && p.y() > 0.06 && p.y() < 3.94 && p.z() > -1e-3 &&
        p.z() < 2.6 + 1e-3)
      c_cov += oracle.covered[i];
    if (p.x() > 5.06 && p.x() < 8.94 && p.y() > 0.06 && p.y() < 3.94 && std::abs(p.z()) < 1e-4) {
      ++b_floor;
      b_cov += oracle.covered[i];
    }
  }
  EXPECT_EQ(c_cov, 0u);
  EXPECT_GT(b_cov, b_floor * 95 / 100) << b_cov << " of " << b_floor;

  // One scan from the start sees less.
  Scanner scanner(world.mesh, sensor, 1);
  CoverageScorer one(s, co);
  one.AddPoints(WorldPoints(scanner.Take(SensorPoseAt(world.start, sensor), 0, 0.0)));
  EXPECT_LT(one.Coverage() + 0.05, oracle.coverage);
  ASSERT_EQ(oracle.curve.size(), 4u);
  for (std::size_t k = 1; k < oracle.curve.size(); ++k)
    EXPECT_GE(oracle.curve[k].second, oracle.curve[k - 1].second);
}

TEST(CoverageOracleTest, DoesNotDependOnTheNumberOfThreads) {
  const World world = ThreeRooms();
  CoverageOptions co;
  co.samples_per_m2 = 50.0;
  const SurfaceSamples s = SampleSurfaces(world.mesh, co);
  OracleOptions oo;
  oo.grid_step_m = 1.5;
  oo.threads = 1;
  const OracleResult a = ComputeOracle(world, CoarseSensor(), RobotOptions(), s, co, oo);
  oo.threads = 3;
  const OracleResult b = ComputeOracle(world, CoarseSensor(), RobotOptions(), s, co, oo);
  ASSERT_EQ(a.positions_xy.size(), b.positions_xy.size());
  EXPECT_EQ(a.covered, b.covered);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.curve, b.curve);
}

TEST(CoverageOracleTest, StartInsideFurnitureIsReportedNotScanned) {
  World world = ThreeRooms();
  world.start.x_m = 3.5;
  world.start.y_m = 3.0;  // inside the crate
  CoverageOptions co;
  co.samples_per_m2 = 20.0;
  const SurfaceSamples s = SampleSurfaces(world.mesh, co);
  const OracleResult r = ComputeOracle(world, CoarseSensor(), RobotOptions(), s, co, OracleOptions());
  EXPECT_EQ(r.status, OracleStatus::kStartBlocked);
  EXPECT_STREQ(ToString(r.status), "start_blocked");
  EXPECT_TRUE(r.positions_xy.empty());
  EXPECT_EQ(r.coverage, 0.0);
  EXPECT_EQ(r.covered.size(), s.size());
  OracleOptions bad;
  bad.grid_step_m = 0.0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

// --- Figure -------------------------------------------------------------------------------

TEST(CoverageFigureTest, WritesAPictureOfTheWorldAndRefusesMismatchedInput) {
  const World world = BoxRoom();
  CoverageOptions co;
  co.samples_per_m2 = 50.0;
  const SurfaceSamples s = SampleSurfaces(world.mesh, co);
  std::vector<std::uint8_t> covered(s.size(), 0);
  for (std::size_t i = 0; i < s.size(); i += 2) covered[i] = 1;
  const std::string path = ::testing::TempDir() + "/coverage_figure.png";
  CoverageFigureOptions fo;
  fo.pixel_m = 0.05;
  fo.margin_m = 0.5;
  WriteCoverageFigure(path, world, s, covered, {world.start.xy()}, {}, fo);
  const GrayImage image = ReadGrayPng(path);
  // box_room's slabs span x -0.5..6.5 and y -0.5..4.5 (0.5 m beyond the wall
  // centrelines): 7 x 5 m plus the margins, at 0.05 m per pixel, and a 22-pixel caption.
  EXPECT_EQ(image.width, 160);
  EXPECT_EQ(image.height, 120 + 22);
  EXPECT_THROW(WriteCoverageFigure(path, world, s, std::vector<std::uint8_t>(3, 0)),
               std::invalid_argument);
  EXPECT_THROW(WriteCoverageFigure(path, world, s, covered, {}, std::vector<std::uint8_t>(3, 1)),
               std::invalid_argument);
  const std::string bad = ::testing::TempDir() + "/no_such_dir/figure.png";
  try {
    WriteCoverageFigure(bad, world, s, covered);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

TEST(CoverageByRoomTest, EachSampleCountsForTheRoomItsFaceLooksIntoWorstFirst) {
  // Rooms A = [0, 2] x [0, 2] and B = [2, 4] x [0, 2] share the wall x = 2 (0 thick).
  const std::vector<TrueRoom> rooms = {{"A", {{0, 0}, {2, 0}, {2, 2}, {0, 2}}},
                                       {"B", {{2, 0}, {4, 0}, {4, 2}, {2, 2}}},
                                       {"C", {{9, 9}, {10, 9}, {10, 10}, {9, 10}}}};
  SurfaceSamples samples;
  std::vector<std::uint8_t> covered, seeable;
  auto add = [&](Eigen::Vector3f p, Eigen::Vector3f n, bool c, bool s) {
    samples.points.push_back(p);
    samples.normals.push_back(n);
    covered.push_back(c);
    seeable.push_back(s);
  };
  // Wall faces at x = 2: four look into A (-x), all covered; four into B (+x), one covered.
  for (int k = 0; k < 4; ++k) {
    add({2.0f, 0.5f + 0.3f * k, 1.0f}, {-1, 0, 0}, true, true);
    add({2.0f, 0.5f + 0.3f * k, 1.0f}, {1, 0, 0}, k == 0, true);
  }
  // B's floor: two samples, one the oracle cannot cover either.
  add({3.0f, 1.0f, 0.0f}, {0, 0, 1}, true, true);
  add({3.5f, 1.0f, 0.0f}, {0, 0, 1}, false, false);
  // Under the floor slab (facing down, below z = 0): no room's.
  add({1.0f, 1.0f, -0.1f}, {0, 0, -1}, false, false);
  const std::vector<RoomCoverage> by_room = CoverageByRoom(rooms, samples, covered, seeable, 2.6);
  ASSERT_EQ(by_room.size(), 2u) << "C has no sample";
  EXPECT_EQ(by_room[0].name, "B");  // worst first
  EXPECT_EQ(by_room[0].samples, 6);
  EXPECT_NEAR(by_room[0].coverage, 2.0 / 6, 1e-9);
  EXPECT_EQ(by_room[0].seeable, 5);
  EXPECT_NEAR(by_room[0].of_oracle, 2.0 / 5, 1e-9);
  EXPECT_EQ(by_room[1].name, "A");
  EXPECT_EQ(by_room[1].samples, 4);
  EXPECT_NEAR(by_room[1].of_oracle, 1.0, 1e-9);
  // Without the oracle: by coverage, and no share of it.
  const std::vector<RoomCoverage> plain = CoverageByRoom(rooms, samples, covered, {}, 2.6);
  ASSERT_EQ(plain.size(), 2u);
  EXPECT_EQ(plain[0].name, "B");
  EXPECT_LT(plain[0].of_oracle, 0.0);
  EXPECT_THROW(CoverageByRoom(rooms, samples, {1, 0}, {}, 2.6), std::invalid_argument);
}

}  // namespace
}  // namespace roomex::sim

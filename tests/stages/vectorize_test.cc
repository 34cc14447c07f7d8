#include "stages/vectorize.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/stages/synthetic.h"

namespace roomex {
namespace {

RangeProfile ProfileOf(const test::Walls& w, const Vec2& origin, double noise, unsigned seed = 3) {
  test::ScanSpec spec;
  spec.origin = origin;
  spec.noise_sigma_m = noise;
  spec.seed = seed;
  spec.elevations_deg = {0.0};
  return Slice(SliceOptions{}).Run(test::SyntheticScan(w, spec)).scanner_band;
}

double LineAngleDiffDeg(const Segment2& a, const Segment2& b) {
  const Vec2 u = (a.b - a.a).normalized(), v = (b.b - b.a).normalized();
  return std::acos(std::min(1.0, std::abs(u.dot(v)))) * 180.0 / kPi;
}

double DistToLine(const Vec2& p, const Segment2& s) {
  const Vec2 d = (s.b - s.a).normalized();
  const Vec2 q = p - s.a;
  return std::abs(q.x() * d.y() - q.y() * d.x());
}

// Every true wall is found once, within `tol_m` and `tol_deg`, and ends near its corners.
void ExpectWalls(const std::vector<LineSegment>& found, const test::Walls& truth, double tol_m,
                 double tol_deg, double end_tol_m) {
  std::string listing;
  for (const LineSegment& l : found)
    listing += "  (" + std::to_string(l.seg.a.x()) + ", " + std::to_string(l.seg.a.y()) + ") -> (" +
               std::to_string(l.seg.b.x()) + ", " + std::to_string(l.seg.b.y()) + ") k " +
               std::to_string(l.first_k) + ".." + std::to_string(l.last_k) + "\n";
  ASSERT_EQ(found.size(), truth.segs.size()) << listing;
  SCOPED_TRACE(listing);
  for (const Segment2& wall : truth.segs) {
    int matches = 0;
    for (const LineSegment& l : found) {
      if (LineAngleDiffDeg(l.seg, wall) > tol_deg) continue;
      if (DistToLine(l.seg.a, wall) > tol_m || DistToLine(l.seg.b, wall) > tol_m) continue;
      ++matches;
      const double e1 = std::min((l.seg.a - wall.a).norm(), (l.seg.a - wall.b).norm());
      const double e2 = std::min((l.seg.b - wall.a).norm(), (l.seg.b - wall.b).norm());
      EXPECT_LT(e1, end_tol_m);
      EXPECT_LT(e2, end_tol_m);
    }
    EXPECT_EQ(matches, 1) << "wall " << wall.a.transpose() << " -> " << wall.b.transpose();
  }
}

TEST(VectorizeTest, FitLinePolarRecoversAKnownLine) {
  // The line x cos(a) + y sin(a) = rho with a = 30 deg, rho = 2.
  const double a = kPi / 6, rho = 2.0;
  std::vector<Vec2> pts;
  for (int i = -5; i <= 5; ++i)
    pts.push_back(rho * Vec2(std::cos(a), std::sin(a)) + 0.3 * i * Vec2(-std::sin(a), std::cos(a)));
  double r, al, rms;
  FitLinePolar(pts, Vec2::Zero(), &r, &al, &rms);
  EXPECT_NEAR(r, rho, 1e-9);
  EXPECT_NEAR(al, a, 1e-9);
  EXPECT_NEAR(rms, 0.0, 1e-9);
}

TEST(VectorizeTest, RecoversTheFourWallsOfARectangleRoom) {
  const test::Walls room = test::RectangleRoom(6, 4);
  for (unsigned seed : {1u, 2u, 3u}) {
    const Segments s = Vectorize(VectorizeOptions{}).Run(ProfileOf(room, {2.2, 1.7}, 0.01, seed));
    ASSERT_EQ(s.status, StageStatus::kOk);
    ExpectWalls(s.lines, room, 0.02, 1.0, 0.1);
  }
}

TEST(VectorizeTest, RecoversTheSixWallsOfAnLShapedCorridor) {
  const test::Walls l = test::LShapedCorridor();
  // From the corner square every wall of the L is in sight.
  const Segments s = Vectorize(VectorizeOptions{}).Run(ProfileOf(l, {7.0, 1.0}, 0.005));
  ExpectWalls(s.lines, l, 0.02, 1.0, 0.15);
}

TEST(VectorizeTest, SegmentsFollowTheProfileOrder) {
  const Segments s = Vectorize(VectorizeOptions{}).Run(ProfileOf(test::RectangleRoom(6, 4), {3, 2}, 0.0));
  for (std::size_t i = 1; i < s.lines.size(); ++i) EXPECT_LT(s.lines[i - 1].first_k, s.lines[i].first_k);
  for (const LineSegment& l : s.lines) EXPECT_GE(l.num_points, VectorizeOptions{}.min_points);
}

TEST(VectorizeTest, EmptyProfileGivesNoSegments) {
  RangeProfile p;
  p.range_m.assign(720, std::nan(""));
  const Segments s = Vectorize(VectorizeOptions{}).Run(p);
  EXPECT_EQ(s.status, StageStatus::kEmptyInput);
  EXPECT_TRUE(s.lines.empty());
}

TEST(VectorizeTest, RejectsBadOptions) {
  VectorizeOptions o;
  o.delta_rho_m = -1;
  EXPECT_THROW(Vectorize{o}, std::invalid_argument);
}

}  // namespace
}  // namespace roomex

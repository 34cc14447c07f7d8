#include "stages/polygon.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/stages/synthetic.h"

namespace roomex {
namespace {

MeasurementPolygon PolygonOf(const test::Walls& w, const Vec2& origin, double max_range_m = 30.0) {
  test::ScanSpec spec;
  spec.origin = origin;
  spec.elevations_deg = {0.0};
  spec.noise_sigma_m = 0.003;
  SliceOptions so;
  so.max_range_m = max_range_m;
  const SliceResult sl = Slice(so).Run(test::SyntheticScan(w, spec));
  const Segments segs = Vectorize(VectorizeOptions{}).Run(sl.scanner_band);
  return BuildMeasurementPolygon(sl.scanner_band, segs, PolygonOptions{});
}

std::string Dump(const std::vector<JumpEdge>& jumps) {
  std::string s;
  for (const JumpEdge& e : jumps)
    s += "  (" + std::to_string(e.seg.a.x()) + ", " + std::to_string(e.seg.a.y()) + ") -> (" +
         std::to_string(e.seg.b.x()) + ", " + std::to_string(e.seg.b.y()) + ")\n";
  return s;
}

MeasurementPolygon Square(double x0, double y0, double side) {
  MeasurementPolygon p;
  p.vertices = {{x0, y0}, {x0 + side, y0}, {x0 + side, y0 + side}, {x0, y0 + side}};
  p.kinds.assign(4, EdgeKind::kJump);
  return p;
}

TEST(PolygonTest, RectangleRoomIsClosedWithoutJumpEdges) {
  const MeasurementPolygon p = PolygonOf(test::RectangleRoom(6, 4), {2.5, 1.5});
  ASSERT_TRUE(CheckRing(p.vertices, 1e-4).ok());
  EXPECT_GT(SignedArea(p.vertices), 0) << "counter-clockwise";
  ExplorationPolygon ep{PolygonOptions{}};
  ASSERT_EQ(ep.Add(p), StageStatus::kOk);
  EXPECT_NEAR(ep.AreaM2(), 24.0, 0.24);
  EXPECT_TRUE(ep.JumpEdges().empty());
}

TEST(PolygonTest, TwoRoomsJoinedByADoorGiveAJumpEdgeAtTheDoor) {
  const test::Walls w = test::TwoRoomsWithDoor(1.5, 2.5);
  const MeasurementPolygon p = PolygonOf(w, {2.5, 2.0});
  ExplorationPolygon ep{PolygonOptions{}};
  ASSERT_EQ(ep.Add(p), StageStatus::kOk);
  const auto jumps = ep.JumpEdges();
  ASSERT_FALSE(jumps.empty());
  // A jump edge starts or ends at a door jamb, (5, 1.5) or (5, 2.5), and leads into room B.
  int at_jamb = 0;
  for (const JumpEdge& e : jumps) {
    for (const Vec2& end : {e.seg.a, e.seg.b}) {
      if ((end - Vec2(5, 1.5)).norm() < 0.1 || (end - Vec2(5, 2.5)).norm() < 0.1) ++at_jamb;
    }
    EXPECT_GE(std::max(e.seg.a.x(), e.seg.b.x()), 4.9);
  }
  EXPECT_GE(at_jamb, 2);
  // The area seen is room A plus a wedge of room B.
  EXPECT_GT(ep.AreaM2(), 20.0);
  EXPECT_LT(ep.AreaM2(), 36.0);
}

TEST(PolygonTest, DoorIntoTheUnknownGivesAJumpEdgeAcrossTheDoor) {
  // Room A alone, with a door in its wall x = 5 and nothing in range behind it: the
  // polygon closes across the doorway itself.
  const test::Walls w{{{{0, 0}, {5, 0}}, {{5, 0}, {5, 1.5}}, {{5, 2.5}, {5, 4}}, {{5, 4}, {0, 4}},
                       {{0, 4}, {0, 0}}},
                      2.6};
  const MeasurementPolygon p = PolygonOf(w, {2.5, 2.0});
  ExplorationPolygon ep{PolygonOptions{}};
  ASSERT_EQ(ep.Add(p), StageStatus::kOk);
  const auto jumps = ep.JumpEdges();
  ASSERT_EQ(jumps.size(), 1u) << Dump(jumps);
  const Segment2& e = jumps[0].seg;
  EXPECT_NEAR(e.a.x(), 5.0, 0.05);
  EXPECT_NEAR(e.b.x(), 5.0, 0.05);
  EXPECT_NEAR(std::min(e.a.y(), e.b.y()), 1.5, 0.05);
  EXPECT_NEAR(std::max(e.a.y(), e.b.y()), 2.5, 0.05);
  EXPECT_NEAR(ep.AreaM2(), 20.0, 0.2);
}

TEST(PolygonTest, SecondScanThroughTheDoorRemovesItsJumpEdges) {
  const test::Walls w = test::TwoRoomsWithDoor(1.2, 2.8);
  ExplorationPolygon ep{PolygonOptions{}};
  ASSERT_EQ(ep.Add(PolygonOf(w, {2.5, 2.0})), StageStatus::kOk);
  ASSERT_EQ(ep.Add(PolygonOf(w, {7.0, 2.0})), StageStatus::kOk);
  EXPECT_NEAR(ep.AreaM2(), 36.0, 0.5);
  EXPECT_TRUE(ep.JumpEdges().empty()) << Dump(ep.JumpEdges());
}

TEST(PolygonTest, OverlappingPolygonsUnite) {
  ExplorationPolygon ep{PolygonOptions{}};
  ASSERT_EQ(ep.Add(Square(0, 0, 2)), StageStatus::kOk);
  ASSERT_EQ(ep.Add(Square(1, 1, 2)), StageStatus::kOk);
  EXPECT_NEAR(ep.AreaM2(), 7.0, 1e-9);
  ASSERT_EQ(ep.Regions().size(), 1u);
  EXPECT_EQ(ep.Regions()[0].outer.size(), 8u);
  EXPECT_TRUE(ep.Contains({2.5, 2.5}));
  EXPECT_FALSE(ep.Contains({2.5, 0.5}));
  // A disjoint square makes a second region.
  ASSERT_EQ(ep.Add(Square(10, 10, 1)), StageStatus::kOk);
  EXPECT_EQ(ep.Regions().size(), 2u);
  EXPECT_NEAR(ep.AreaM2(), 8.0, 1e-9);
}

TEST(PolygonTest, UnionAroundAnObstacleLeavesAHole) {
  ExplorationPolygon ep{PolygonOptions{}};
  // Four strips around the square [1,2]x[1,2].
  MeasurementPolygon strips[4];
  strips[0].vertices = {{0, 0}, {3, 0}, {3, 1}, {0, 1}};
  strips[1].vertices = {{0, 2}, {3, 2}, {3, 3}, {0, 3}};
  strips[2].vertices = {{0, 0}, {1, 0}, {1, 3}, {0, 3}};
  strips[3].vertices = {{2, 0}, {3, 0}, {3, 3}, {2, 3}};
  for (auto& s : strips) {
    s.kinds.assign(4, EdgeKind::kReal);
    ASSERT_EQ(ep.Add(s), StageStatus::kOk);
  }
  ASSERT_EQ(ep.Regions().size(), 1u);
  EXPECT_EQ(ep.Regions()[0].holes.size(), 1u);
  EXPECT_NEAR(ep.AreaM2(), 8.0, 1e-9);
}

TEST(PolygonTest, JumpEdgesShorterThanDeltaRAreDropped) {
  ExplorationPolygon ep{PolygonOptions{}};
  MeasurementPolygon p;
  // A 4x4 square whose top edge is real but for a 0.5 m and a 1.0 m jump gap.
  p.vertices = {{0, 0}, {4, 0}, {4, 4}, {3.5, 4}, {3.0, 4}, {2.0, 4}, {1.0, 4}, {0, 4}};
  p.kinds = {EdgeKind::kReal, EdgeKind::kReal, EdgeKind::kReal, EdgeKind::kJump,
             EdgeKind::kReal, EdgeKind::kJump, EdgeKind::kReal, EdgeKind::kReal};
  ASSERT_EQ(ep.Add(p), StageStatus::kOk);
  const auto jumps = ep.JumpEdges();
  ASSERT_EQ(jumps.size(), 1u);
  EXPECT_NEAR(jumps[0].length_m(), 1.0, 1e-9);
  // Explored side on the left: the edge runs right to left along the top (y = 4).
  EXPECT_LT(jumps[0].seg.b.x(), jumps[0].seg.a.x());
}

TEST(PolygonTest, RejectsDegenerateAndSelfIntersectingPolygons) {
  ExplorationPolygon ep{PolygonOptions{}};
  ASSERT_EQ(ep.Add(Square(0, 0, 1)), StageStatus::kOk);
  struct Case {
    Ring2 ring;
    RingCheck::Problem problem;
    const char* words;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Case cases[] = {
      {{{0, 0}, {1, 1}}, RingCheck::Problem::kTooFewVertices, "vertices"},
      {{{0, 0}, {1, 0}, {2, 0}}, RingCheck::Problem::kZeroArea, "degenerate"},
      {{{0, 0}, {2, 2}, {2, 0}, {0, 3}}, RingCheck::Problem::kSelfIntersecting, "intersect"},
      {{{0, 0}, {nan, 0}, {1, 1}}, RingCheck::Problem::kNonFinite, "not finite"},
      {{{0, 0}, {1, 0}, {1, 0}, {0, 1}}, RingCheck::Problem::kRepeatedVertex, "repeats"},
  };
  for (const Case& c : cases) {
    const RingCheck check = CheckRing(c.ring, 1e-4);
    EXPECT_EQ(check.problem, c.problem);
    EXPECT_NE(check.message.find(c.words), std::string::npos) << check.message;
    MeasurementPolygon p;
    p.vertices = c.ring;
    p.kinds.assign(c.ring.size(), EdgeKind::kReal);
    std::string error;
    EXPECT_EQ(ep.Add(p, &error), StageStatus::kInvalidInput);
    EXPECT_NE(error.find("rejected"), std::string::npos);
    EXPECT_NEAR(ep.AreaM2(), 1.0, 1e-12) << "EP unchanged after a rejected polygon";
  }
}

}  // namespace
}  // namespace roomex

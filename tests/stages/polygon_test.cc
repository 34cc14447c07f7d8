#include "stages/polygon.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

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

// A door 0.9 m wide in the top wall of a 4 x 4 room, closed by two jump pieces that meet
// in a shallow V (two scans' jump edges across one door, seen from two places), each
// shorter than Δr; and two 0.5 m jump pieces meeting at the room's corner.
TEST(PolygonTest, JumpPiecesMeetingInAShallowVAreOneJumpEdgeButACornerIsNot) {
  MeasurementPolygon p;
  p.vertices = {{0, 0}, {4, 0}, {4, 3.5}, {4, 4}, {3.5, 4}, {2.9, 4}, {2.45, 4.1}, {2.0, 4}, {0, 4}};
  p.kinds = {EdgeKind::kReal, EdgeKind::kReal, EdgeKind::kJump, EdgeKind::kJump, EdgeKind::kReal,
             EdgeKind::kJump, EdgeKind::kJump, EdgeKind::kReal, EdgeKind::kReal};
  ExplorationPolygon ep{PolygonOptions{}};
  ASSERT_EQ(ep.Add(p), StageStatus::kOk);
  const auto jumps = ep.JumpEdges();
  ASSERT_EQ(jumps.size(), 1u) << Dump(jumps);
  EXPECT_NEAR(jumps[0].seg.a.x(), 2.9, 1e-9);
  EXPECT_NEAR(jumps[0].seg.b.x(), 2.0, 1e-9);
  EXPECT_NEAR(jumps[0].seg.a.y(), 4.0, 1e-9);
  // Joining only collinear pieces, as before: the door is lost (neither half is Δr long).
  PolygonOptions collinear_only;
  collinear_only.jump_chain_turn_deg = 0.0;
  ExplorationPolygon ep0{collinear_only};
  ASSERT_EQ(ep0.Add(p), StageStatus::kOk);
  EXPECT_TRUE(ep0.JumpEdges().empty()) << Dump(ep0.JumpEdges());
}

TEST(PolygonTest, ChainedChordsFollowTheStraightestPieceAndStopAtSharpTurns) {
  // A zig-zag of three pieces turning 20 degrees each way, then a right angle.
  const double t = 20.0 * M_PI / 180.0;
  const Vec2 a(0, 0), b(0.5, 0), c = b + 0.5 * Vec2(std::cos(t), std::sin(t)), d = c + Vec2(0.5, 0),
             e = d + Vec2(0, 0.7);
  const std::vector<Segment2> pieces = {{c, d}, {a, b}, {d, e}, {b, c}};
  const std::vector<Segment2> chords = ChainedChords(pieces, 1.0, 0.6);
  ASSERT_EQ(chords.size(), 2u);
  const bool first = chords[0].a.isApprox(a);
  EXPECT_TRUE(chords[first ? 0 : 1].a.isApprox(a) && chords[first ? 0 : 1].b.isApprox(d));
  EXPECT_TRUE(chords[first ? 1 : 0].a.isApprox(d) && chords[first ? 1 : 0].b.isApprox(e));
  // With a 10 degree limit nothing joins and every piece is shorter than 0.6 m but the last.
  const std::vector<Segment2> apart = ChainedChords(pieces, 10.0 * M_PI / 180.0, 0.6);
  ASSERT_EQ(apart.size(), 1u);
  EXPECT_TRUE(apart[0].a.isApprox(d) && apart[0].b.isApprox(e));
  // Five 0.5 m pieces each turning 50 degrees the same way: a chain ends once it has turned
  // more than the limit in all, so no chord curls back over the pieces.
  std::vector<Segment2> curl;
  Vec2 p(0, 0);
  for (int i = 0; i < 5; ++i) {
    const double h = i * 50.0 * M_PI / 180.0;
    const Vec2 q = p + 0.5 * Vec2(std::cos(h), std::sin(h));
    curl.push_back({p, q});
    p = q;
  }
  const std::vector<Segment2> curled = ChainedChords(curl, 60.0 * M_PI / 180.0, 0.0);
  ASSERT_EQ(curled.size(), 3u) << "pieces 1-2, 3-4 and 5: no chain turns more than 60 in all";
  EXPECT_TRUE(curled[0].a.isApprox(curl[0].a) && curled[0].b.isApprox(curl[1].b));
  EXPECT_EQ(ChainedChords(curl, 110.0 * M_PI / 180.0, 0.0).size(), 2u) << "pieces 1-3 and 4-5";
  // A closed loop is one chain; its chord has no length, so nothing comes back.
  const std::vector<Segment2> loop = {{{0, 0}, {0.3, 0}}, {{0.3, 0}, {0.3, 0.3}}, {{0.3, 0.3}, {0, 0}}};
  EXPECT_TRUE(ChainedChords(loop, 3.0, 0.01).empty());
  EXPECT_EQ(ChainedChords(loop, 0.0, 0.01).size(), 3u) << "no joint is straight: three chords";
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

// A star-shaped polygon around `c` with random radii and edge kinds (a scan's P_i).
MeasurementPolygon RandomStar(std::mt19937* rng, const Vec2& c, int n) {
  std::uniform_real_distribution<double> radius(1.0, 6.0), coin(0.0, 1.0);
  MeasurementPolygon p;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    p.vertices.push_back(c + radius(*rng) * Vec2(std::cos(a), std::sin(a)));
    p.kinds.push_back(coin(*rng) < 0.6 ? EdgeKind::kReal : EdgeKind::kJump);
  }
  return p;
}

double Length(const std::vector<std::pair<Segment2, EdgeKind>>& edges, EdgeKind kind) {
  double l = 0.0;
  for (const auto& e : edges)
    if (e.second == kind) l += e.first.length();
  return l;
}

TEST(PolygonTest, CuttingEpIntoTilesChangesNeitherItsJumpEdgesNorItsAreaNorItsBoundary) {
  PolygonOptions whole;
  whole.tile_m = 0.0;
  for (const double tile_m : {1.0, 2.5, 8.0}) {
    PolygonOptions cut;
    cut.tile_m = tile_m;
    ExplorationPolygon a{whole}, b{cut};
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> step(-3.0, 3.0);
    Vec2 at(0.3, -0.2);
    // A walk of scans, and an axis-aligned room whose real walls lie on tile lines.
    MeasurementPolygon room = Square(-4, -4, 8);
    room.kinds = {EdgeKind::kReal, EdgeKind::kJump, EdgeKind::kReal, EdgeKind::kReal};
    ASSERT_EQ(a.Add(room), StageStatus::kOk);
    ASSERT_EQ(b.Add(room), StageStatus::kOk);
    for (int i = 0; i < 25; ++i) {
      at += Vec2(step(rng), step(rng));
      const MeasurementPolygon p = RandomStar(&rng, at, 40);
      ASSERT_EQ(a.Add(p), StageStatus::kOk);
      ASSERT_EQ(b.Add(p), StageStatus::kOk);
    }
    SCOPED_TRACE("tile_m " + std::to_string(tile_m));
    EXPECT_NEAR(b.AreaM2(), a.AreaM2(), 1e-6 * a.AreaM2());
    EXPECT_GT(b.Regions().size(), a.Regions().size()) << "EP is cut into pieces";
    const auto ea = a.BoundaryEdges(), eb = b.BoundaryEdges();
    EXPECT_NEAR(Length(eb, EdgeKind::kReal), Length(ea, EdgeKind::kReal), 1e-6);
    EXPECT_NEAR(Length(eb, EdgeKind::kJump), Length(ea, EdgeKind::kJump), 1e-6);
    const auto ja = a.JumpEdges(), jb = b.JumpEdges();
    ASSERT_FALSE(ja.empty());
    ASSERT_EQ(jb.size(), ja.size()) << "whole:\n" << Dump(ja) << "tiled:\n" << Dump(jb);
    for (const JumpEdge& e : ja) {
      bool found = false;
      for (const JumpEdge& f : jb)
        found |= (e.seg.a - f.seg.a).norm() < 1e-6 && (e.seg.b - f.seg.b).norm() < 1e-6;
      EXPECT_TRUE(found) << "jump edge missing from the tiled EP:\n" << Dump({e});
    }
    std::uniform_real_distribution<double> coord(-20.0, 20.0);
    int inside = 0;
    for (int i = 0; i < 3000; ++i) {
      const Vec2 q(coord(rng), coord(rng));
      inside += a.Contains(q);
      ASSERT_EQ(b.Contains(q), a.Contains(q)) << q.transpose();
    }
    EXPECT_GT(inside, 100);
    // Points on the tile lines, where the pieces meet.
    int on_lines_inside = 0;
    for (int k = -2; k <= 2; ++k)
      for (double u = -10.0; u <= 10.0; u += 0.37) {
        for (const Vec2& q : {Vec2(k * tile_m, u), Vec2(u, k * tile_m)}) {
          on_lines_inside += a.Contains(q);
          ASSERT_EQ(b.Contains(q), a.Contains(q)) << q.transpose();
        }
      }
    EXPECT_GT(on_lines_inside, 10);
    const Ring2 box = {{-3, -3}, {5, -3}, {5, 5}, {-3, 5}};
    EXPECT_NEAR(b.IntersectionAreaM2(box), a.IntersectionAreaM2(box), 1e-6);
  }
}

TEST(PolygonTest, APolygonFarOutOrOverTooManyTilesIsRefusedAndEpKeepsWhatItHad) {
  ExplorationPolygon ep{PolygonOptions{}};  // tiles of 8 m
  ASSERT_EQ(ep.Add(Square(0, 0, 2)), StageStatus::kOk);
  std::string error;
  EXPECT_EQ(ep.Add(Square(3e6, 0, 1), &error), StageStatus::kInvalidInput);
  EXPECT_NE(error.find("farther than"), std::string::npos) << error;
  EXPECT_EQ(ep.Add(Square(-300, -300, 600), &error), StageStatus::kInvalidInput);
  EXPECT_NE(error.find("tiles"), std::string::npos) << error;
  EXPECT_NEAR(ep.AreaM2(), 4.0, 1e-12);
  EXPECT_EQ(ep.Regions().size(), 1u);
  PolygonOptions tiny;
  tiny.tile_m = 0.01;
  EXPECT_THROW(tiny.Validate(), std::exception);
}

}  // namespace
}  // namespace roomex

#include "stages/nbv2d.h"

#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

namespace roomex {
namespace {

// Explored: [0, 8] x [0, 9]; unknown beyond x = 8 and y = 9.
OccupancyGrid OpenGrid() {
  GridOptions o;
  OccupancyGrid g(o);
  g.MarkExplored({{{0, 0}, {8, 0}, {8, 9}, {0, 9}}});
  g.UpdateTraversable();
  return g;
}

TEST(Nbv2dTest, SubtendedAngle) {
  EXPECT_NEAR(SubtendedAngleRad({0, 0}, {{1, 0}, {0, 1}}), kPi / 2, 1e-12);
  EXPECT_NEAR(SubtendedAngleRad({0, 0}, {{1, -1}, {1, 1}}), kPi / 2, 1e-12);
}

TEST(Nbv2dTest, CandidateStandsInFrontOfTheMidpointOnTheExploredSide) {
  const OccupancyGrid g = OpenGrid();
  // Explored side on the left: an edge running up at x = 8 has the inside at x < 8.
  const std::vector<JumpEdge> jumps = {{{{8, 4}, {8, 6}}}};
  const DistanceField df(g, {2, 5});
  const Nbv2dResult r = Nbv2d(Nbv2dOptions{}, 30.0).Run(jumps, g, df, {{2, 5}}, {});
  ASSERT_EQ(r.candidates.size(), 1u);
  EXPECT_EQ(r.best, 0);
  EXPECT_NEAR((r.candidates[0].position_world - Vec2(7.4, 5)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(r.candidates[0].path_m, 5.4, 0.05);
}

TEST(Nbv2dTest, CriterionIsEquationThree) {
  const OccupancyGrid g = OpenGrid();
  const std::vector<JumpEdge> jumps = {{{{8, 4}, {8, 6}}}, {{{6, 9}, {4, 9}}}};
  const Vec2 robot(2, 5);
  const DistanceField df(g, robot);
  const Nbv2dResult r = Nbv2d(Nbv2dOptions{}, 30.0).Run(jumps, g, df, {robot}, {});
  ASSERT_EQ(r.candidates.size(), 2u);
  EXPECT_DOUBLE_EQ(r.k1, 30.0);
  EXPECT_DOUBLE_EQ(r.k2, 0.5);
  for (const Candidate& c : r.candidates) {
    ASSERT_EQ(c.status, Candidate::Status::kOk);
    const double sum = SubtendedAngleRad(c.position_world, jumps[0].seg) +
                       SubtendedAngleRad(c.position_world, jumps[1].seg);
    EXPECT_NEAR(c.distance_term, 30.0 / c.path_m, 1e-9);
    EXPECT_NEAR(c.angle_term, 0.5 * sum, 1e-9);
    EXPECT_NEAR(c.score, c.distance_term + c.angle_term, 1e-12);
  }
  // The second edge's candidate (5, 8.4) is nearer along the path than (7.4, 5)? No:
  // |(2,5)-(5,8.4)| = 4.53 < 5.4, so it has the larger 1/d term and wins.
  EXPECT_EQ(r.best, 1);
}

TEST(Nbv2dTest, VisitedAndUnreachableCandidatesAreSpent) {
  const OccupancyGrid g = OpenGrid();
  const std::vector<JumpEdge> jumps = {{{{8, 4}, {8, 6}}}, {{{6, 9}, {4, 9}}}};
  const DistanceField df(g, {2, 5});
  Nbv2dOptions no_retry;
  no_retry.unreachable_retries = 0;
  const Nbv2dResult r = Nbv2d(no_retry, 30.0).Run(jumps, g, df, {{7.4, 5.1}}, {{5, 8.4}});
  EXPECT_EQ(r.candidates[0].status, Candidate::Status::kVisited);
  EXPECT_EQ(r.candidates[1].status, Candidate::Status::kUnreachable);
  EXPECT_EQ(r.best, -1);
}

// The goal in front of the edge y = 9 was given up (say furniture seen late blocked it):
// the edge gets a spot away from it, until unreachable_retries goals near it were given up.
TEST(Nbv2dTest, AnEdgeWhoseSpotWasGivenUpGetsAnotherSpotAFewTimes) {
  const OccupancyGrid g = OpenGrid();
  const std::vector<JumpEdge> jumps = {{{{6, 9}, {4, 9}}}};
  const DistanceField df(g, {2, 5});
  const Nbv2dOptions options;  // unreachable_retries = 2
  std::vector<Vec2> failed = {{5, 8.4}};
  // Given up by the loop or stall guard (not as unreachable): the edge is spent at once.
  EXPECT_EQ(Nbv2d(options, 30.0).Run(jumps, g, df, {}, failed, {}).best, -1);
  const Nbv2dResult once = Nbv2d(options, 30.0).Run(jumps, g, df, {}, failed, failed);
  ASSERT_EQ(once.best, 0);
  EXPECT_GT((once.candidates[0].position_world - failed[0]).norm(), options.visited_radius_m);
  EXPECT_LT(once.candidates[0].position_world.y(), 9.0) << "still in front of the edge";
  failed.push_back(once.candidates[0].position_world);
  const Nbv2dResult twice = Nbv2d(options, 30.0).Run(jumps, g, df, {}, failed, failed);
  ASSERT_EQ(twice.best, 0);
  failed.push_back(twice.candidates[0].position_world);
  const Nbv2dResult spent = Nbv2d(options, 30.0).Run(jumps, g, df, {}, failed, failed);
  EXPECT_EQ(spent.candidates[0].status, Candidate::Status::kUnreachable);
  EXPECT_EQ(spent.best, -1);
}

TEST(Nbv2dTest, JumpEdgesWithNothingUnknownBehindAreClosed) {
  OccupancyGrid g = OpenGrid();
  // Behind the edge at x = 8 lies a wall (occupied), behind y = 9 explored space.
  std::vector<Vec2> wall;
  for (double y = 3.0; y <= 7.0; y += 0.02) wall.push_back({8.3, y});
  g.MarkOccupied(wall);
  g.MarkExplored({{{3, 9}, {7, 9}, {7, 12}, {3, 12}}});
  g.UpdateTraversable();
  const std::vector<JumpEdge> jumps = {{{{8, 4}, {8, 6}}}, {{{6, 9}, {4, 9}}}, {{{8, 1}, {8, 2}}}};
  EXPECT_LT(OpenFraction(jumps[0], g, 0.3), 0.01);
  EXPECT_LT(OpenFraction(jumps[1], g, 0.3), 0.01);
  EXPECT_GT(OpenFraction(jumps[2], g, 0.3), 0.99);
  const DistanceField df(g, {2, 5});
  const Nbv2dResult r = Nbv2d(Nbv2dOptions{}, 30.0).Run(jumps, g, df, {}, {});
  EXPECT_EQ(r.candidates[0].status, Candidate::Status::kClosed);
  EXPECT_EQ(r.candidates[1].status, Candidate::Status::kClosed);
  EXPECT_EQ(r.candidates[2].status, Candidate::Status::kOk);
  EXPECT_EQ(r.best, 2);
  EXPECT_DOUBLE_EQ(r.k2, 1.0) << "N counts open jump edges only";
}

TEST(Nbv2dTest, BlockedSpotMovesToTheNearestFreeOne) {
  GridOptions o;
  OccupancyGrid g(o);
  g.MarkExplored({{{0, 0}, {8, 0}, {8, 9}, {0, 9}}});
  std::vector<Vec2> post;  // an obstacle right where the candidate would stand
  for (double y = 4.8; y <= 5.2; y += 0.02) post.push_back({7.4, y});
  g.MarkOccupied(post);
  g.UpdateTraversable();
  const std::vector<JumpEdge> jumps = {{{{8, 4}, {8, 6}}}};
  const DistanceField df(g, {2, 5});
  const Nbv2dResult r = Nbv2d(Nbv2dOptions{}, 30.0).Run(jumps, g, df, {}, {});
  ASSERT_EQ(r.candidates[0].status, Candidate::Status::kOk);
  EXPECT_TRUE(g.Traversable(g.ToCell(r.candidates[0].position_world)));
  EXPECT_LT(r.candidates[0].position_world.x(), 8.0);
}

// A room [0, 6] x [2.8, 6] explored, its wall along y = 2.8 with a door at x 2.5-3.5. Seen
// through the door at a slant, a thin wedge of the corridor below is explored too, but the
// doorway between them is not, so no spot of the wedge can be reached and none of the
// room sees the wedge's edge. The robot scanned at (4.5, 3.4), 1.8 m from the edge.
struct SlantedDoor {
  OccupancyGrid grid{GridOptions{}};
  JumpEdge edge{{{2.9, 2.4}, {1.0, 0.5}}};
  SlantedDoor() {
    grid.MarkExplored({{{0, 2.8}, {6, 2.8}, {6, 6}, {0, 6}}, {{2.9, 2.4}, {1.0, 0.5}, {1.5, 0.5}}});
    std::vector<Vec2> wall;
    for (double x = 0.0; x <= 6.0; x += 0.02)
      if (x < 2.5 || x > 3.5) wall.push_back({x, 2.8});
    grid.MarkOccupied(wall);
    grid.UpdateTraversable();
  }
};

TEST(Nbv2dTest, AWedgeSeenAtASlantThroughADoorDrawsTheRobotToTheDoorway) {
  const SlantedDoor w;
  const Vec2 scan(4.5, 3.4);
  const DistanceField df(w.grid, scan);
  Nbv2dOptions off;
  off.peek_gain_m = 0.0;
  const Nbv2dResult without = Nbv2d(off, 30.0).Run({w.edge}, w.grid, df, {scan}, {});
  ASSERT_EQ(without.candidates.size(), 1u);
  EXPECT_NE(without.candidates[0].status, Candidate::Status::kOk) << "the wedge itself is out of reach";
  const Nbv2dResult with = Nbv2d(Nbv2dOptions{}, 30.0).Run({w.edge}, w.grid, df, {scan}, {});
  ASSERT_EQ(with.candidates[0].status, Candidate::Status::kOk);
  EXPECT_EQ(with.best, 0);
  const Vec2 p = with.candidates[0].position_world;
  EXPECT_TRUE(w.grid.Traversable(w.grid.ToCell(p)));
  EXPECT_TRUE(std::isfinite(df.DistanceM(p)));
  // In the room, just inside the door, and much nearer to the edge than the scan was.
  EXPECT_GT(p.y(), 2.8);
  EXPECT_LT(PointSegmentDistance(p, w.edge.seg), 0.8);
  EXPECT_GT(PointSegmentDistance(scan, w.edge.seg), 1.7);
}

TEST(Nbv2dTest, EachStandInForAnEdgeOutOfReachGainsOnItSoTheyEnd) {
  const SlantedDoor w;
  // Scan at every stand-in the edge draws (nothing new is seen in this test): each is
  // nearer to the edge than every scan before by at least peek_gain_m, so they end.
  const Nbv2dOptions options;
  std::vector<Vec2> scans = {{4.5, 3.4}};
  double nearest = PointSegmentDistance(scans[0], w.edge.seg);
  int stand_ins = 0;
  for (; stand_ins < 50; ++stand_ins) {
    const DistanceField df(w.grid, scans.back());
    const Nbv2dResult r = Nbv2d(options, 30.0).Run({w.edge}, w.grid, df, scans, {});
    if (r.best < 0) break;
    const Vec2 p = r.candidates[0].position_world;
    const double d = PointSegmentDistance(p, w.edge.seg);
    EXPECT_LE(d, nearest - options.peek_gain_m + 1e-9) << "stand-in " << stand_ins;
    nearest = std::min(nearest, d);
    scans.push_back(p);
  }
  EXPECT_GE(stand_ins, 1);
  EXPECT_LE(stand_ins, static_cast<int>(1.8 / options.peek_gain_m));
}

// A wall line along y = 3 from x = 0 to 6 (explored below it), fitted across a door: returns
// back it every 0.1 m except over x 2.0-2.9 (a 0.9 m door seen at a grazing angle) and
// x 4.5-4.8 (a 0.3 m gap of missing returns, narrower than any door).
TEST(Nbv2dTest, AWallLineThatNoReturnBacksOverADoorsWidthIsAFrontier) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({{{0, 0}, {6, 0}, {6, 3}, {0, 3}}});
  std::vector<Vec2> returns;
  for (double x = 0.0; x <= 6.0 + 1e-9; x += 0.1)
    if (!(x > 2.0 && x < 2.9) && !(x > 4.5 && x < 4.8)) returns.push_back({x, 3.0});
  g.MarkOccupied(returns);
  g.UpdateTraversable();
  // EP's boundary runs counter-clockwise; the top edge, right to left, is the wall line.
  const std::vector<std::pair<Segment2, EdgeKind>> boundary = {
      {{{0, 0}, {6, 0}}, EdgeKind::kReal},
      {{{6, 0}, {6, 3}}, EdgeKind::kJump},
      {{{6, 3}, {0, 3}}, EdgeKind::kReal},
      {{{0, 3}, {0, 0}}, EdgeKind::kReal}};
  const std::vector<JumpEdge> open = UnbackedRealEdges(boundary, g, 0.6, 1.0);
  // The bottom and left edges are backed by nothing either (no returns there): they come
  // back whole; of the wall line, only the door.
  std::vector<JumpEdge> on_wall;
  for (const JumpEdge& e : open)
    if (std::abs(e.seg.a.y() - 3.0) < 1e-9 && std::abs(e.seg.b.y() - 3.0) < 1e-9) on_wall.push_back(e);
  ASSERT_EQ(on_wall.size(), 1u);
  const Segment2& door = on_wall[0].seg;
  EXPECT_GT(door.a.x(), door.b.x()) << "directed as the boundary runs: explored side on the left";
  EXPECT_NEAR(door.a.x(), 2.85, 0.1);
  EXPECT_NEAR(door.b.x(), 2.05, 0.1);
  EXPECT_EQ(open.size(), 3u) << "the wall line's door, the bottom and left edges";
  // The door is a frontier with a candidate below it, facing it.
  const DistanceField df(g, {3.0, 1.0});
  const Nbv2dResult r = Nbv2d(Nbv2dOptions{}, 30.0).Run(on_wall, g, df, {{3.0, 1.0}}, {});
  ASSERT_EQ(r.best, 0);
  EXPECT_NEAR(r.candidates[0].position_world.x(), 2.45, 0.1);
  EXPECT_LT(r.candidates[0].position_world.y(), 3.0);
  // The sample budget: past it, edges are skipped and counted, not looked at.
  int skipped = 0;
  EXPECT_TRUE(UnbackedRealEdges(boundary, g, 0.6, 1.0, 10, &skipped).empty());
  EXPECT_EQ(skipped, 3);
}

// The same wall line, but EP bulges into the door as two real edges of 0.45 m each (a
// door seen at a slant from two places): together they are a door wide.
TEST(Nbv2dTest, ABulgeOfShortUnbackedWallEdgesAcrossADoorIsOneFrontier) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({{{0, 0}, {6, 0}, {6, 3}, {2.9, 3}, {2.45, 3.05}, {2.0, 3}, {0, 3}}});
  std::vector<Vec2> returns;
  for (int i = 0; i <= 60; ++i)
    if (i <= 20 || i >= 29) returns.push_back({0.1 * i, 3.0});
  g.MarkOccupied(returns);
  g.UpdateTraversable();
  const std::vector<std::pair<Segment2, EdgeKind>> boundary = {
      {{{6, 3}, {2.9, 3}}, EdgeKind::kReal},
      {{{2.9, 3}, {2.45, 3.05}}, EdgeKind::kReal},
      {{{2.45, 3.05}, {2.0, 3}}, EdgeKind::kReal},
      {{{2.0, 3}, {0, 3}}, EdgeKind::kReal}};
  const std::vector<JumpEdge> open = UnbackedRealEdges(boundary, g, 0.6, 1.0);
  ASSERT_EQ(open.size(), 1u);
  EXPECT_GT(open[0].seg.a.x(), open[0].seg.b.x()) << "directed as the boundary runs";
  EXPECT_GE(open[0].length_m(), 0.6);
  EXPECT_LE(open[0].length_m(), 0.9);
  // Edge by edge (no joint may turn), neither half is long enough.
  EXPECT_TRUE(UnbackedRealEdges(boundary, g, 0.6, 0.0).empty());
}

// A corridor [0, 80] x [0, 3] explored, with jump edges every 4 m along its far wall
// (y = 3, unknown beyond) and one at its end; walls between the rooms are left out.
TEST(Nbv2dTest, BoundingFarPathsChoosesAsEveryPathExactAndSettlesLessWhenANearOneWins) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({{{0, 0}, {80, 0}, {80, 3}, {0, 3}}});
  std::vector<Vec2> wall;
  for (double x = 0; x <= 80; x += 0.02) wall.push_back({x, -0.02});
  g.MarkOccupied(wall);
  g.UpdateTraversable();
  std::vector<JumpEdge> jumps;
  for (double x = 2; x < 78; x += 4) jumps.push_back({{{x + 1, 3}, {x, 3}}});
  jumps.push_back({{{80, 0.5}, {80, 2.5}}});
  for (const Vec2& robot : {Vec2(5, 1.5), Vec2(40, 1.5), Vec2(77, 1.5)}) {
    for (const std::vector<Vec2>& visited :
         {std::vector<Vec2>{robot}, std::vector<Vec2>{{3.5, 2.4}, {7.5, 2.4}, {11.5, 2.4}}}) {
      Nbv2dOptions all, bounded;
      all.exact_path_m = 0.0;
      bounded.exact_path_m = 10.0;
      const DistanceField df_all(g, robot), df_bounded(g, robot);
      const Nbv2dResult a = Nbv2d(all, 30.0).Run(jumps, g, df_all, visited, {});
      const Nbv2dResult b = Nbv2d(bounded, 30.0).Run(jumps, g, df_bounded, visited, {});
      SCOPED_TRACE("robot at " + std::to_string(robot.x()));
      ASSERT_GE(a.best, 0);
      ASSERT_EQ(a.best, b.best);
      const Candidate& ca = a.candidates[a.best];
      const Candidate& cb = b.candidates[b.best];
      EXPECT_TRUE(cb.path_exact);
      EXPECT_NEAR(ca.score, cb.score, 1e-9);
      EXPECT_NEAR(ca.path_m, cb.path_m, 1e-9);
      EXPECT_LE((ca.position_world - cb.position_world).norm(), 1e-9);
      // Every candidate left with a bound has a path at least that long.
      for (std::size_t k = 0; k < b.candidates.size(); ++k)
        if (b.candidates[k].status == Candidate::Status::kOk && !b.candidates[k].path_exact) {
          EXPECT_GT(b.candidates[k].path_m, bounded.exact_path_m);
          EXPECT_LE(b.candidates[k].path_m, a.candidates[k].path_m + 1e-6);
          EXPECT_GE(b.candidates[k].score, a.candidates[k].score - 1e-9);
        }
      if (robot.x() == 40.0) {  // a near frontier wins: the far ends of the corridor are never settled
        EXPECT_LT(df_bounded.cells_settled(), df_all.cells_settled() / 2);
      }
    }
  }
}


// Points every 2 cm along the segment a-b (a wall for MarkOccupied).
std::vector<Vec2> WallPoints(const Vec2& a, const Vec2& b) {
  std::vector<Vec2> pts;
  const int n = static_cast<int>(std::ceil((b - a).norm() / 0.02));
  for (int i = 0; i <= n; ++i) pts.push_back(a + (b - a) * (static_cast<double>(i) / n));
  return pts;
}

// A walled room [0, 8] x [0, 9], explored, with two openings: a 0.8 m gap in its east
// wall (x = 8, 4.6 < y < 5.4) onto a pocket 0.4 m deep, walled, that no scan has seen;
// and a 2 m gap in its north wall (y = 9, 1 < x < 3) onto unexplored space. An inner
// wall along y = 7 for 3.5 < x < 8 keeps the pocket's side from seeing the north gap.
// A table (an obstacle below the high band, not a wall) stands before the north gap.
OccupancyGrid RoomWithAPocketAndAnOpening() {
  GridOptions o;
  OccupancyGrid g(o);
  g.MarkExplored({{{0, 0}, {8, 0}, {8, 9}, {0, 9}}});
  for (const auto& [a, b] : std::vector<std::pair<Vec2, Vec2>>{
           {{0, 0}, {8, 0}}, {{0, 0}, {0, 9}}, {{8, 0}, {8, 4.6}}, {{8, 5.4}, {8, 9}},
           {{0, 9}, {1, 9}}, {{3, 9}, {8, 9}}, {{3.5, 7}, {8, 7}},
           {{8, 4.6}, {8.4, 4.6}}, {{8, 5.4}, {8.4, 5.4}}, {{8.4, 4.6}, {8.4, 5.4}}}) {
    g.MarkOccupied(WallPoints(a, b));
    g.MarkWalls(WallPoints(a, b));
  }
  g.MarkOccupied(WallPoints({1.5, 8.5}, {2.5, 8.5}));
  g.UpdateTraversable();
  return g;
}

TEST(Nbv2dTest, VisibleUnknownAreaIsTheUnexploredSpaceInSightWithinRange) {
  const OccupancyGrid g = RoomWithAPocketAndAnOpening();
  // From in front of the pocket: only the pocket (0.4 x 0.8 m, to a cell).
  const double pocket = VisibleUnknownM2(g, {7.4, 5.0}, 30.0);
  EXPECT_GT(pocket, 0.1);
  EXPECT_LT(pocket, 0.45);
  // From below the north gap: the space beyond it, up to the grid's edge and past it to
  // the sensor's range (the gap subtends about 0.9 rad from (2, 8): ~400 m^2 at 30 m).
  // The table does not hide it: the scanner sees over what stands below the high band.
  const double beyond = VisibleUnknownM2(g, {2.0, 8.0}, 30.0);
  EXPECT_GT(beyond, 100.0);
  // Within a range that ends inside the room, nothing unexplored is in sight.
  EXPECT_DOUBLE_EQ(VisibleUnknownM2(g, {2.0, 4.0}, 2.0), 0.0);
  // Counting stops once the area asked for is reached.
  const double enough = VisibleUnknownM2(g, {2.0, 8.0}, 30.0, 5.0);
  EXPECT_GE(enough, 5.0);
  EXPECT_LT(enough, beyond);
}

// The pocket's edge is the nearest frontier, but a scan in front of it would see less
// than min_gain_m2 of unexplored space: it is passed over for the north gap's.
TEST(Nbv2dTest, ACandidateThatWouldSeeAlmostNothingUnexploredIsPassedOver) {
  const OccupancyGrid g = RoomWithAPocketAndAnOpening();
  const std::vector<JumpEdge> jumps = {{{{8, 4.6}, {8, 5.4}}}, {{{3, 9}, {1, 9}}}};
  const Vec2 robot(6.5, 3.0);
  const DistanceField df(g, robot);
  ASSERT_GT(OpenFraction(jumps[0], g, 0.3), 0.99) << "the pocket is unknown behind its edge";
  Nbv2dOptions off;
  off.min_gain_m2 = 0.0;
  const Nbv2dResult without = Nbv2d(off, 30.0).Run(jumps, g, df, {robot}, {});
  EXPECT_EQ(without.best, 0) << "nearest: the paper's criterion takes the pocket";
  const Nbv2dOptions on;  // min_gain_m2 = 0.5
  const Nbv2dResult with = Nbv2d(on, 30.0).Run(jumps, g, df, {robot}, {});
  EXPECT_EQ(with.candidates[0].status, Candidate::Status::kNoGain);
  EXPECT_GE(with.candidates[0].visible_unknown_m2, 0.0);
  EXPECT_LT(with.candidates[0].visible_unknown_m2, on.min_gain_m2);
  EXPECT_EQ(with.best, 1);
  EXPECT_GE(with.candidates[1].visible_unknown_m2, on.min_gain_m2);
  // A spot found to see too little before is passed over without its rays: what a spot
  // sees only shrinks as the map grows.
  const Nbv2dResult again =
      Nbv2d(on, 30.0).Run(jumps, g, df, {robot}, {}, {}, {with.candidates[0].position_world});
  EXPECT_EQ(again.candidates[0].status, Candidate::Status::kNoGain);
  EXPECT_LT(again.candidates[0].visible_unknown_m2, 0.0) << "not looked at again";
  EXPECT_EQ(again.best, 1);
}

}  // namespace
}  // namespace roomex

#include "stages/nbv2d.h"

#include <gtest/gtest.h>

#include <cmath>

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
  const Nbv2dResult r = Nbv2d(Nbv2dOptions{}, 30.0).Run(jumps, g, df, {{7.4, 5.1}}, {{5, 8.4}});
  EXPECT_EQ(r.candidates[0].status, Candidate::Status::kVisited);
  EXPECT_EQ(r.candidates[1].status, Candidate::Status::kUnreachable);
  EXPECT_EQ(r.best, -1);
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
  for (const Vec2 robot : {Vec2(5, 1.5), Vec2(40, 1.5), Vec2(77, 1.5)}) {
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
      if (robot.x() == 40.0)  // a near frontier wins: the far ends of the corridor are never settled
        EXPECT_LT(df_bounded.cells_settled(), df_all.cells_settled() / 2);
    }
  }
}

}  // namespace
}  // namespace roomex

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

}  // namespace
}  // namespace roomex

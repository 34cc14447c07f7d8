#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "stages/grid.h"
#include "stages/plan.h"

namespace roomex {
namespace {

// A 10 x 6 m explored area with a wall at x = 5 from y = 0 to y = wall_top.
OccupancyGrid WalledGrid(double wall_top, double radius = 0.3) {
  GridOptions o;
  o.robot_radius_m = radius;
  OccupancyGrid g(o);
  g.MarkExplored({{{0, 0}, {10, 0}, {10, 6}, {0, 6}}});
  std::vector<Vec2> wall;
  for (double y = 0; y <= wall_top; y += 0.02) wall.push_back({5.0, y});
  g.MarkOccupied(wall);
  g.UpdateTraversable();
  return g;
}

TEST(GridTest, InflatesObstaclesByTheRobotRadius) {
  const OccupancyGrid g = WalledGrid(3.0, 0.3);
  EXPECT_FALSE(g.Traversable(g.ToCell({5.0, 1.0})));
  EXPECT_FALSE(g.Traversable(g.ToCell({5.25, 1.0})));
  EXPECT_TRUE(g.Traversable(g.ToCell({5.45, 1.0})));
  EXPECT_NEAR(g.DistanceToObstacleM(g.ToCell({6.0, 1.0})), 1.0, 0.06);
  EXPECT_FALSE(g.Traversable(g.ToCell({11.0, 1.0}))) << "outside the explored area";
}

TEST(GridTest, GrowingKeepsWhatWasMarked) {
  OccupancyGrid g(GridOptions{});
  g.MarkOccupied({{1.0, 1.0}});
  const std::size_t before = g.CountFlag(OccupancyGrid::kOccupied);
  g.MarkOccupied({{-20.0, 15.0}});
  EXPECT_TRUE(g.Occupied(g.ToCell({1.0, 1.0})));
  EXPECT_TRUE(g.Occupied(g.ToCell({-20.0, 15.0})));
  EXPECT_EQ(g.CountFlag(OccupancyGrid::kOccupied), before + 1);
}

// The clearance a whole-grid recomputation gives: the distance from each cell centre to
// the nearest occupied cell centre, capped.
void ExpectClearanceAsRecomputed(const OccupancyGrid& g, int step) {
  std::vector<CellIndex> occupied;
  for (int y = 0; y < g.height(); ++y)
    for (int x = 0; x < g.width(); ++x)
      if (g.Occupied({x, y})) occupied.push_back({x, y});
  const double cap = g.options().clearance_cap_m;
  int wrong = 0;
  for (int y = 0; y < g.height(); ++y)
    for (int x = 0; x < g.width(); ++x) {
      double best = cap;
      for (const CellIndex& o : occupied)
        best = std::min(best, g.resolution_m() * std::hypot(o.ix - x, o.iy - y));
      const bool traversable =
          g.Explored({x, y}) && !g.Occupied({x, y}) && best > g.RequiredClearanceM();
      if (std::abs(g.DistanceToObstacleM({x, y}) - best) > 1e-4 ||
          g.Traversable({x, y}) != traversable) {
        if (++wrong <= 3)
          ADD_FAILURE() << "step " << step << " cell (" << x << ", " << y << "): clearance "
                        << g.DistanceToObstacleM({x, y}) << " instead of " << best;
      }
    }
  EXPECT_EQ(wrong, 0) << "step " << step;
}

TEST(GridTest, UpdatingOnlyWhatAScanChangedGivesTheClearanceOfAWholeRecomputation) {
  GridOptions o;
  o.resolution_m = 0.1;
  o.margin_m = 0.5;  // small, so that the grid grows often, in every direction
  o.clearance_cap_m = 1.0;
  OccupancyGrid g(o);
  std::uint32_t seed = 7;
  auto uniform = [&seed](double lo, double hi) {
    seed = seed * 1664525u + 1013904223u;
    return lo + (hi - lo) * (seed >> 8) / double(1u << 24);
  };
  Vec2 at(0.0, 0.0);
  for (int step = 0; step < 12; ++step) {
    // A "scan" a few metres on: an explored box around it and a few walls and blobs.
    at += Vec2(uniform(-3.0, 3.0), uniform(-3.0, 3.0));
    const double hx = uniform(1.0, 3.0), hy = uniform(1.0, 3.0);
    g.MarkExplored({{{at.x() - hx, at.y() - hy}, {at.x() + hx, at.y() - hy},
                     {at.x() + hx, at.y() + hy}, {at.x() - hx, at.y() + hy}}});
    std::vector<Vec2> points;
    for (int k = 0; k < 40; ++k) points.push_back(at + Vec2(uniform(-hx, hx), hy));
    for (int k = 0; k < 10; ++k) points.push_back(at + Vec2(uniform(-hx, hx), uniform(-hy, hy)));
    g.MarkOccupied(points);
    g.UpdateTraversable();
    ExpectClearanceAsRecomputed(g, step);
  }
}

TEST(GridTest, ANewObstacleRecomputesOnlyTheCellsWithinTheClearanceCapOfIt) {
  OccupancyGrid g(GridOptions{});  // 0.05 m cells, cap 2 m
  g.MarkExplored({{{0, 0}, {60, 0}, {60, 60}, {0, 60}}});
  g.MarkOccupied({{1.0, 1.0}});
  g.UpdateTraversable();
  const std::size_t cells = static_cast<std::size_t>(g.width()) * g.height();
  EXPECT_EQ(g.last_update_cells(), cells) << "the first update computes the whole grid";
  g.MarkOccupied({{30.0, 30.0}});
  g.UpdateTraversable();
  // The point's cell grown by the cap on each side for the cells that can change, and by
  // the cap again for the obstacles that can be nearest to them: 161 x 161 cells.
  EXPECT_LE(g.last_update_cells(), 161u * 161u);
  EXPECT_GT(g.last_update_cells(), 0u);
  EXPECT_NEAR(g.DistanceToObstacleM(g.ToCell({31.0, 30.0})), 1.0, 0.06);
  EXPECT_NEAR(g.DistanceToObstacleM(g.ToCell({40.0, 30.0})), 2.0, 1e-6) << "capped";
}

TEST(GridTest, MarksTheInsideOfAPolygonExplored) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({{{0, 0}, {2, 0}, {2, 1}, {0, 1}}});
  EXPECT_EQ(g.CountFlag(OccupancyGrid::kExplored), 40u * 20u);
}

// What room detection asks of a loop: how much of it is explored. A triangle over a
// 2 x 1 m explored strip, a 1 x 1 m explored square it cuts in half along its diagonal,
// and unexplored space: 2 + 0.5 m^2, to within half a cell along the outlines.
TEST(GridTest, TheExploredAreaInsideARingIsThatOfItsExploredCells) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({{{0, 0}, {2, 0}, {2, 1}, {0, 1}}});
  g.MarkExplored({{{0, 3}, {1, 3}, {1, 4}, {0, 4}}});
  const Ring2 triangle = {{0, 0}, {4, 0}, {0, 4}};  // x + y <= 4
  EXPECT_NEAR(g.ExploredAreaInsideM2(triangle), 2.5, 0.05);
  // Off the grid: nothing.
  EXPECT_EQ(g.ExploredAreaInsideM2({{100, 100}, {101, 100}, {101, 101}}), 0.0);
}

TEST(PlanTest, GoesAroundAWall) {
  const OccupancyGrid g = WalledGrid(4.0);
  PlanOptions known_only;  // through explored cells only: round the wall's top end
  known_only.unknown_is_free = false;
  const PlanResult r = PlanPath(g, {2, 1}, {8, 1}, known_only);
  ASSERT_EQ(r.status, PlanStatus::kOk);
  // Around the wall's end (5, 4) with 0.3 m clearance: at least the two straight legs.
  const double lower = (Vec2(5, 4.3) - Vec2(2, 1)).norm() + (Vec2(8, 1) - Vec2(5, 4.3)).norm();
  EXPECT_GT(r.length_m, lower - 0.05);
  EXPECT_LT(r.length_m, lower * 1.1);
  for (const Vec2& p : r.path_world) EXPECT_TRUE(g.Traversable(g.ToCell(p)) || p == Vec2(2, 1));
  const DistanceField df(g, {2, 1}, known_only);
  EXPECT_NEAR(df.DistanceM({8, 1}), r.length_m, 0.1 * r.length_m);
}

TEST(PlanTest, ReportsAClosedWallAndBlockedGoals) {
  const OccupancyGrid g = WalledGrid(6.0);
  PlanOptions known_only;
  known_only.unknown_is_free = false;
  EXPECT_EQ(PlanPath(g, {2, 1}, {8, 1}, known_only).status, PlanStatus::kNoPath);
  EXPECT_EQ(PlanPath(g, {2, 1}, {5.0, 1}, known_only).status, PlanStatus::kGoalBlocked);
  EXPECT_EQ(PlanPath(g, {5.0, 1}, {8, 1}, known_only).status, PlanStatus::kStartBlocked);
  const DistanceField df(g, {2, 1}, known_only);
  EXPECT_TRUE(std::isinf(df.DistanceM({8, 1})));
  EXPECT_NEAR(df.DistanceM({2, 4}), 3.0, 0.1);
}

TEST(PlanTest, OptimisticPlanningCrossesUnexploredSpaceButNotObstacles) {
  // The wall closes the explored area [0,10]x[0,6], but around its ends (y < 0, y > 6)
  // nothing was seen: an optimistic path goes round through the unexplored margin.
  const OccupancyGrid g = WalledGrid(6.0);
  PlanOptions optimistic;
  optimistic.unknown_is_free = true;
  const PlanResult r = PlanPath(g, {2, 1}, {8, 1}, optimistic);
  ASSERT_EQ(r.status, PlanStatus::kOk);
  bool left_explored = false;
  for (const Vec2& p : r.path_world) left_explored |= p.y() < 0.0 || p.y() > 6.0;
  EXPECT_TRUE(left_explored);
  const double lower = 2 * std::hypot(3.0, 1.3);  // round the wall's end at (5, -0.3)
  EXPECT_GT(r.length_m, lower - 0.05);
  // Never through the wall or closer to it than the robot's radius.
  for (std::size_t i = 1; i < r.path_world.size(); ++i)
    for (int k = 0; k <= 20; ++k) {
      const Vec2 p = r.path_world[i - 1] + (r.path_world[i] - r.path_world[i - 1]) * (k / 20.0);
      EXPECT_GT(g.DistanceToObstacleM(g.ToCell(p)), 0.25) << p.transpose();
    }
  // The goal itself must be explored and free.
  EXPECT_EQ(PlanPath(g, {2, 1}, {8, 7}, optimistic).status, PlanStatus::kGoalBlocked);
  // Known cells only (the default): the wall closes the way.
  EXPECT_EQ(PlanPath(g, {2, 1}, {8, 1}).status, PlanStatus::kNoPath);
}

// A robot among chairs: obstacles seen since it arrived leave no traversable cell within
// start_snap_m of it. It got there, so it can get out: the search starts at the nearest
// traversable cell reachable over cells that are merely not occupied. Without that, the
// whole map looked unreachable and the exploration ended "done".
TEST(PlanTest, ARobotBoxedInByInflationEscapesToTheOpenMap) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({{{0, 0}, {8, 0}, {8, 6}, {0, 6}}});
  // Chairs around (2, 3), 0.25 m away on three sides, a 0.5 m wide gap open towards +x
  // (narrower than the robot's 0.6 m on the map, but it is where the robot came in).
  std::vector<Vec2> legs;
  for (double t = -0.5; t <= 0.5; t += 0.02) legs.push_back({2.0 - 0.25, 3.0 + t});
  for (double x = 1.75; x <= 2.5; x += 0.02) {
    legs.push_back({x, 3.0 - 0.25});
    legs.push_back({x, 3.0 + 0.25});
  }
  g.MarkOccupied(legs);
  g.UpdateTraversable();
  ASSERT_FALSE(g.Traversable(g.ToCell({2.0, 3.0})));
  PlanOptions no_escape;
  no_escape.escape_m = 0.0;
  const DistanceField stuck(g, {2.0, 3.0}, no_escape);
  EXPECT_FALSE(stuck.start_ok());
  const DistanceField df(g, {2.0, 3.0}, PlanOptions{});
  ASSERT_TRUE(g.Traversable(g.ToCell({3.0, 3.0})));
  for (double x = 2.0; x <= 2.9; x += 0.05)
    ASSERT_FALSE(g.Occupied(g.ToCell({x, 3.0}))) << x;
  ASSERT_TRUE(g.Explored(g.ToCell({2.0, 3.0})));
  ASSERT_TRUE(df.start_ok());
  EXPECT_TRUE(std::isfinite(df.DistanceM({6.0, 3.0})));
  EXPECT_GT(df.DistanceM({6.0, 3.0}), 3.9);
  EXPECT_EQ(PlanPath(g, {2.0, 3.0}, {6.0, 3.0}).status, PlanStatus::kOk);
}

// A wall across an 8 x 6 m room with a 0.56 m gap: the robot (0.6 m) does not fit on the
// map, though such a gap is often a passage it drove through, its sides a cell too close
// from scan noise. The distance field crosses it as a squeeze, at squeeze_cost times its
// length, and only where nothing better exists: a wide gap elsewhere is preferred.
TEST(PlanTest, ASqueezeIsCrossedOnlyWhenThereIsNoOtherWayAndCostsMore) {
  auto grid_with_gaps = [](bool wide_gap_too) {
    OccupancyGrid g(GridOptions{});
    g.MarkExplored({{{0, 0}, {8, 0}, {8, 6}, {0, 6}}});
    std::vector<Vec2> wall;
    for (double y = 0; y <= 6.0; y += 0.02) {
      const bool narrow = y > 2.72 && y < 3.28;          // 0.56 m
      const bool wide = wide_gap_too && y > 4.5 && y < 5.8;
      if (!narrow && !wide) wall.push_back({4.0, y});
    }
    g.MarkOccupied(wall);
    g.UpdateTraversable();
    return g;
  };
  const OccupancyGrid narrow_only = grid_with_gaps(false);
  PlanOptions hard;
  hard.squeeze_m = 0.0;
  EXPECT_FALSE(std::isfinite(DistanceField(narrow_only, {2, 3}, hard).DistanceM({6, 3})));
  const DistanceField squeezed(narrow_only, {2, 3}, PlanOptions{});
  const double through = squeezed.DistanceM({6, 3});
  ASSERT_TRUE(std::isfinite(through)) << "the squeeze is crossed";
  EXPECT_GT(through, 4.0 + 0.3 * (PlanOptions{}.squeeze_cost - 1.0)) << "and costs more";
  // With a wide gap as well, the way round is cheaper than the squeeze.
  const OccupancyGrid both = grid_with_gaps(true);
  const double round = DistanceField(both, {2, 3}, PlanOptions{}).DistanceM({6, 3});
  EXPECT_LT(round, through);
  EXPECT_NEAR(round, DistanceField(both, {2, 3}, hard).DistanceM({6, 3}), 1e-6);
  // A gap narrower than the robot less squeeze_m stays closed.
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({{{0, 0}, {8, 0}, {8, 6}, {0, 6}}});
  std::vector<Vec2> wall;
  for (double y = 0; y <= 6.0; y += 0.02)
    if (!(y > 2.82 && y < 3.18)) wall.push_back({4.0, y});  // 0.36 m
  g.MarkOccupied(wall);
  g.UpdateTraversable();
  EXPECT_FALSE(std::isfinite(DistanceField(g, {2, 3}, PlanOptions{}).DistanceM({6, 3})));
}

}  // namespace
// A 40 x 30 m explored floor with a 2 x 2 m box walled in at its far end (the floor
// behind furniture): asking for the box must not search the whole floor to learn that
// no path leads there, and neither must asking for a cell on a wall. Distances to
// reachable cells stay those of a field that was never asked about the box.
TEST(PlanTest, ACutOffPocketIsUnreachableWithoutSearchingTheWholeFloor) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({{{0, 0}, {40, 0}, {40, 30}, {0, 30}}});
  std::vector<Vec2> box;
  for (double t = 0.0; t <= 3.0; t += 0.02) {
    box.push_back({35.0 + t, 25.0});
    box.push_back({35.0 + t, 28.0});
    box.push_back({35.0, 25.0 + t});
    box.push_back({38.0, 25.0 + t});
  }
  g.MarkOccupied(box);
  g.UpdateTraversable();
  const Vec2 in_box(36.5, 26.5), on_wall(35.0, 26.5), far(30.0, 5.0);
  ASSERT_TRUE(g.Traversable(g.ToCell(in_box)));
  ASSERT_FALSE(g.Traversable(g.ToCell(on_wall)));
  const std::size_t floor_cells = static_cast<std::size_t>(40 * 30 / (0.05 * 0.05));

  const DistanceField df(g, {2, 2});
  EXPECT_TRUE(std::isinf(df.DistanceM(on_wall)));
  EXPECT_EQ(df.cells_settled(), 0u) << "a cell no path may enter needs no search";
  EXPECT_TRUE(std::isinf(df.DistanceM(in_box)));
  EXPECT_GT(df.pocket_cells(), 0u);
  EXPECT_LT(df.cells_settled(), floor_cells / 4) << "the search stopped near the start";
  // Every other cell of the box is known at once.
  const std::size_t settled = df.cells_settled();
  EXPECT_TRUE(std::isinf(df.DistanceM(in_box + Vec2(0.5, 0.5))));
  EXPECT_EQ(df.cells_settled(), settled);
  // A reachable cell far away: the distance of a field never asked about the box. A
  // bounded query is exact too, as it was when an unreachable answer settled the floor.
  const DistanceField fresh(g, {2, 2});
  bool exact = false;
  EXPECT_FLOAT_EQ(df.DistanceWithinM(far, 5.0, &exact), fresh.DistanceM(far));
  EXPECT_TRUE(exact);
  EXPECT_FLOAT_EQ(df.DistanceM(far), fresh.DistanceM(far));
  EXPECT_NEAR(df.DistanceM(far), 28.0 + (M_SQRT2 - 1.0) * 3.0, 0.2);  // 8-connected
}

// A cut-off part larger than a pocket probe holds is still found unreachable (by a search
// of the reachable floor).
TEST(PlanTest, ALargeCutOffPartIsStillUnreachable) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({{{0, 0}, {20, 0}, {20, 10}, {0, 10}}});
  std::vector<Vec2> wall;
  for (double y = 0; y <= 10.0; y += 0.02) wall.push_back({8.0, y});
  g.MarkOccupied(wall);
  g.UpdateTraversable();
  // The part beyond the wall: 12 x 10 m, far more cells than a probe floods.
  ASSERT_GT(12.0 * 10.0 / (0.05 * 0.05), 2.0 * DistanceField::kMaxPocketCells);
  const DistanceField df(g, {2, 5});
  EXPECT_TRUE(std::isinf(df.DistanceM({19, 5})));
  EXPECT_EQ(df.pocket_cells(), 0u);
  EXPECT_NEAR(df.DistanceM({6, 5}), 4.0, 0.1);
}

// A 100 x 20 m floor: a corridor along its bottom (y < 4) and a hall above it, open to it
// only at the far end (x > 98). From the middle of the corridor, the way to a box in the
// hall runs along the corridor's one half and comes back along the hall. A field that
// settles towards the box gives every distance the plain field gives, in the box and out
// of it, but does not settle the corridor's other half.
TEST(PlanTest, AFieldTowardsABoxAnswersExactlyAndSettlesTheWayThere) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({{{0, 0}, {100, 0}, {100, 20}, {0, 20}}});
  std::vector<Vec2> wall;
  for (double x = 0.0; x <= 98.0; x += 0.02) wall.push_back({x, 4.0});
  g.MarkOccupied(wall);
  g.UpdateTraversable();
  const Vec2 start(50, 2);
  const Eigen::AlignedBox2d box(Vec2(90, 10), Vec2(94, 14));
  const DistanceField plain(g, start), toward(g, start, PlanOptions{}, box);
  for (const Vec2& p : {Vec2(92, 12), Vec2(90.5, 13.5), Vec2(93.9, 10.1)})
    EXPECT_FLOAT_EQ(toward.DistanceM(p), plain.DistanceM(p)) << p.transpose();
  // Round the wall's end, (48.3, 2.3) and then (-6.3, 7.7), in 8-connected steps.
  EXPECT_NEAR(toward.DistanceM({92, 12}), 46.0 + M_SQRT2 * 2.3 + 1.4 + M_SQRT2 * 6.3, 0.5);
  // The plain field settles the whole corridor (half of it is nearer than the box), the
  // other about its one half.
  EXPECT_LT(toward.cells_settled(), 0.7 * plain.cells_settled());
  EXPECT_FALSE(toward.exhausted());
  // Cells outside the box are exact too (their search goes on from where it stopped).
  for (const Vec2& p : {Vec2(10, 15), Vec2(30, 1), Vec2(99, 19)})
    EXPECT_FLOAT_EQ(toward.DistanceM(p), plain.DistanceM(p)) << p.transpose();
  bool exact = false;
  EXPECT_FLOAT_EQ(toward.DistanceWithinM({5, 18}, 1.0, &exact), plain.DistanceM({5, 18}));
  EXPECT_TRUE(exact) << "a field towards a box answers bounded queries exactly";
}

}  // namespace roomex

#include "stages/room_entry.h"

#include <gtest/gtest.h>

namespace roomex {
namespace {

// A 5 x 4 m room with walls on its boundary, all of it explored.
const Ring2 kRoomRing = {{0.1, 0.1}, {5.1, 0.1}, {5.1, 4.1}, {0.1, 4.1}};

OccupancyGrid WalledGrid(const std::vector<Vec2>& extra_obstacles = {}) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({kRoomRing});
  std::vector<Vec2> walls = extra_obstacles;
  for (double t = 0.1; t <= 5.1; t += 0.02) walls.insert(walls.end(), {{t, 0.1}, {t, 4.1}});
  for (double t = 0.1; t <= 4.1; t += 0.02) walls.insert(walls.end(), {{0.1, t}, {5.1, t}});
  g.MarkOccupied(walls);
  g.UpdateTraversable();
  return g;
}

Room RoomOf(const Ring2& ring) {
  Room r;
  r.polygon = ring;
  r.cuboid = Eigen::AlignedBox3d(Eigen::Vector3d(0.1, 0.1, 0), Eigen::Vector3d(5.1, 4.1, 2.3));
  return r;
}

TEST(RoomEntryTest, PicksTheSpotWithTheMostClearanceInsideTheRoom) {
  const OccupancyGrid g = WalledGrid();
  const DistanceField df(g, {1.0, 1.0});
  const std::optional<Vec2> spot = RoomEntry(RoomEntryOptions{}).Run(RoomOf(kRoomRing), g, df, {});
  ASSERT_TRUE(spot.has_value());
  // The centre line y = 2.1 is 2 m from the long walls; along it the short walls are
  // farther, so the best spot is near the centre.
  EXPECT_NEAR(spot->y(), 2.1, 0.15);
  EXPECT_GT(spot->x(), 1.5);
  EXPECT_LT(spot->x(), 3.7);
}

TEST(RoomEntryTest, SkipsSpotsNearGoalsThatFailed) {
  const OccupancyGrid g = WalledGrid();
  const DistanceField df(g, {1.0, 1.0});
  const RoomEntry entry{RoomEntryOptions{}};
  const Vec2 first = *entry.Run(RoomOf(kRoomRing), g, df, {});
  const std::optional<Vec2> second = entry.Run(RoomOf(kRoomRing), g, df, {first});
  ASSERT_TRUE(second.has_value());
  EXPECT_GE((*second - first).norm(), RoomEntryOptions{}.spent_radius_m);
}

TEST(RoomEntryTest, ARoomTheRobotCannotReachHasNoSpot) {
  const OccupancyGrid g = WalledGrid();
  const DistanceField df(g, {1.0, 1.0});
  // A room drawn outside the explored map: no cell of it is reachable.
  const Ring2 far = {{20, 20}, {24, 20}, {24, 23}, {20, 23}};
  Room r = RoomOf(far);
  r.cuboid = Eigen::AlignedBox3d(Eigen::Vector3d(20, 20, 0), Eigen::Vector3d(24, 23, 2.3));
  EXPECT_FALSE(RoomEntry(RoomEntryOptions{}).Run(r, g, df, {}).has_value());
}

// A walled hall from x = 0 to length_m, y = 0 to width_m, all of it explored; and the room
// that is its stretch from x0 to x1.
OccupancyGrid HallGrid(double length_m, double width_m) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({{{0, 0}, {length_m, 0}, {length_m, width_m}, {0, width_m}}});
  std::vector<Vec2> walls;
  for (double x = 0; x <= length_m; x += 0.02) walls.insert(walls.end(), {{x, 0.0}, {x, width_m}});
  for (double y = 0; y <= width_m; y += 0.02) walls.insert(walls.end(), {{0.0, y}, {length_m, y}});
  g.MarkOccupied(walls);
  g.UpdateTraversable();
  return g;
}
Room HallStretch(double x0, double x1, double width_m) {
  Room r = RoomOf({{x0, 0}, {x1, 0}, {x1, width_m}, {x0, width_m}});
  r.cuboid = Eigen::AlignedBox3d(Eigen::Vector3d(x0, 0, 0), Eigen::Vector3d(x1, width_m, 2.3));
  return r;
}

// A narrow room at the end of a 100 m corridor: its best spot has 0.5 m of clearance,
// less than the path term (0.01 x 100 m) takes off its score. A room is not one the robot
// cannot enter because it is far.
TEST(RoomEntryTest, AFarRoomStillHasASpot) {
  const OccupancyGrid g = HallGrid(101, 1.2);
  const DistanceField df(g, {0.6, 0.6});
  const std::optional<Vec2> spot =
      RoomEntry(RoomEntryOptions{}).Run(HallStretch(99, 101, 1.2), g, df, {});
  ASSERT_TRUE(spot.has_value());
  EXPECT_NEAR(spot->y(), 0.6, 0.1);
  EXPECT_GT(df.DistanceM(*spot) * RoomEntryOptions{}.path_weight,
            g.DistanceToObstacleM(g.ToCell(*spot)));
}

// A 60 x 2 m hall entered from its one end: its best spots lie along its middle line, the
// nearest of them best. Finding it must not search the hall to its far end.
TEST(RoomEntryTest, ALongRoomIsNotSearchedToItsFarEnd) {
  const OccupancyGrid g = HallGrid(60, 2);
  const DistanceField df(g, {1.5, 1.0});
  const std::optional<Vec2> spot =
      RoomEntry(RoomEntryOptions{}).Run(HallStretch(0, 60, 2), g, df, {});
  ASSERT_TRUE(spot.has_value());
  EXPECT_NEAR(spot->y(), 1.0, 0.06);
  EXPECT_LT(spot->x(), 3.0);
  const double hall_cells = 60.0 * 2.0 / (g.resolution_m() * g.resolution_m());
  EXPECT_LT(static_cast<double>(df.cells_settled()), 0.25 * hall_cells);
}

TEST(RoomEntryOptionsTest, RejectsBadValuesNamingTheField) {
  RoomEntryOptions o;
  o.step_cells = 0.1;
  try {
    o.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("room_entry.step_cells", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace roomex

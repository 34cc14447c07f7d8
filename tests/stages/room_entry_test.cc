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

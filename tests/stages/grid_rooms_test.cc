#include "stages/grid_rooms.h"

#include <gtest/gtest.h>

#include <cmath>

#include "stages/polygon.h"
#include "stages/ring.h"

namespace roomex {
namespace {

// Two 5 x 4 m rooms side by side, x in [0, 5] and [5.1, 10.1], y in [0, 4], joined by a
// 0.9 m door in the wall between them; everything explored unless `unexplored_right`.
OccupancyGrid TwoRoomsGrid(bool unexplored_right_half = false) {
  OccupancyGrid g(GridOptions{});
  const Ring2 left = {{0, 0}, {5.05, 0}, {5.05, 4}, {0, 4}};
  const Ring2 right = {{5.05, 0}, {10.1, 0}, {10.1, 4}, {5.05, 4}};
  const Ring2 right_part = {{5.05, 0}, {7.5, 0}, {7.5, 4}, {5.05, 4}};
  g.MarkExplored({left});
  g.MarkExplored({unexplored_right_half ? right_part : right});
  std::vector<Vec2> walls;
  for (double t = 0; t <= 10.1; t += 0.02) walls.insert(walls.end(), {{t, 0}, {t, 4}});
  for (double t = 0; t <= 4; t += 0.02) {
    walls.insert(walls.end(), {{0, t}, {10.1, t}});
    if (t < 1.5 || t > 2.4) walls.push_back({5.05, t});  // the door: y in [1.5, 2.4]
  }
  g.MarkOccupied(walls);
  g.UpdateTraversable();
  return g;
}

GridRoomDetector Detector() { return GridRoomDetector(GridRoomsOptions{}, RoomsOptions{}); }

TEST(GridRoomsTest, ADoorNarrowerThanLambdaSeparatesTwoRooms) {
  const std::vector<Room> rooms = Detector().Run(TwoRoomsGrid(), {}, /*closed_only=*/true);
  ASSERT_EQ(rooms.size(), 2u);
  for (const Room& r : rooms) {
    EXPECT_NEAR(r.area_m2, 20.0, 1.5);
    EXPECT_GT(SignedArea(r.polygon), 0.0) << "counter-clockwise";
    const bool left = PointInRing(r.polygon, {2.5, 2.0});
    const bool right = PointInRing(r.polygon, {7.6, 2.0});
    EXPECT_NE(left, right) << "each region is one room";
  }
}

TEST(GridRoomsTest, AnOpenRegionWaitsForTheFinalPass) {
  const OccupancyGrid g = TwoRoomsGrid(/*unexplored_right_half=*/true);
  const std::vector<Room> online = Detector().Run(g, {}, /*closed_only=*/true);
  ASSERT_EQ(online.size(), 1u);
  EXPECT_TRUE(PointInRing(online[0].polygon, {2.5, 2.0}));
  const std::vector<Room> final_pass = Detector().Run(g, {}, /*closed_only=*/false);
  EXPECT_EQ(final_pass.size(), 2u);
}

TEST(GridRoomsTest, KnownRoomsAreNotFoundAgain) {
  const OccupancyGrid g = TwoRoomsGrid();
  Room known;
  known.polygon = {{0, 0}, {5.05, 0}, {5.05, 4}, {0, 4}};
  const std::vector<Room> rooms = Detector().Run(g, {known}, true);
  ASSERT_EQ(rooms.size(), 1u);
  EXPECT_TRUE(PointInRing(rooms[0].polygon, {7.6, 2.0}));
  GridRoomsOptions off;
  off.enabled = false;
  EXPECT_TRUE(GridRoomDetector(off, RoomsOptions{}).Run(g, {}, true).empty());
}

TEST(GridRoomsTest, AWideOpeningJoinsTheSpacesIntoOneRoom) {
  // A doorway wider than door_width_m is no door: one region.
  GridRoomsOptions o;
  o.door_width_m = 0.6;
  EXPECT_EQ(GridRoomDetector(o, RoomsOptions{}).Run(TwoRoomsGrid(), {}, true).size(), 1u);
}

// Online, only a window around the robot is looked at: a room wholly inside it is found;
// one the window cuts counts as open and waits (the final pass sees the whole grid).
TEST(GridRoomsTest, AWindowFindsTheRoomsInsideItAndTreatsCutOnesAsOpen) {
  const OccupancyGrid g = TwoRoomsGrid();
  const GridRoomDetector d = Detector();
  // x in [-1, 6.5]: the left room whole, the right one cut at x = 6.5.
  const Eigen::AlignedBox2d window(Vec2(-1.0, -1.0), Vec2(6.5, 5.0));
  const std::vector<Room> online = d.Run(g, {}, /*closed_only=*/true, window);
  ASSERT_EQ(online.size(), 1u);
  EXPECT_TRUE(PointInRing(online[0].polygon, {2.5, 2.0}));
  EXPECT_NEAR(online[0].area_m2, 20.0, 1.5);
  EXPECT_EQ(d.Run(g, {}, /*closed_only=*/true).size(), 2u) << "no window: both rooms";
  // The window around a robot, by grid_rooms.window_m.
  const Eigen::AlignedBox2d around = d.WindowAround({2.5, 2.0});
  EXPECT_NEAR(around.min().x(), 2.5 - GridRoomsOptions{}.window_m, 1e-9);
}

}  // namespace
}  // namespace roomex

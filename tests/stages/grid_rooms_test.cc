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
  g.MarkWalls(walls);  // the high band sees them too
  g.UpdateTraversable();
  return g;
}

GridRoomDetector Detector() { return GridRoomDetector(GridRoomsOptions{}, RoomsOptions{}); }

TEST(GridRoomsTest, ADoorNarrowerThanLambdaSeparatesTwoRooms) {
  const std::vector<Room> rooms = Detector().Run(TwoRoomsGrid(), {}, /*closed_only=*/true);
  ASSERT_EQ(rooms.size(), 2u);
  for (const Room& r : rooms) {
    EXPECT_NEAR(r.area_m2, 20.0, 2.0);  // less the walls, at 0.1 m cells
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

TEST(GridRoomsTest, AnOpeningWiderThanADoorSeparatesRoomsOnlyByProminence) {
  // The 0.9 m opening is wider than a 0.6 m door. Without the prominence rule the spaces
  // are one region; with it they are two rooms, since each room's clearance (2 m at its
  // middle) rises far above the opening's (0.45 m).
  GridRoomsOptions o;
  o.door_width_m = 0.6;
  o.min_prominence_m = 0.0;
  EXPECT_EQ(GridRoomDetector(o, RoomsOptions{}).Run(TwoRoomsGrid(), {}, true).size(), 1u);
  o.min_prominence_m = 0.2;
  EXPECT_EQ(GridRoomDetector(o, RoomsOptions{}).Run(TwoRoomsGrid(), {}, true).size(), 2u);
  // A prominence the rooms do not reach joins them again.
  o.min_prominence_m = 1.8;
  EXPECT_EQ(GridRoomDetector(o, RoomsOptions{}).Run(TwoRoomsGrid(), {}, true).size(), 1u);
}

// A room whose whole front is open onto a corridor (lab cubicles): no door, no loop of
// walls, only the room's clearance peaking above the opening's. Room [0,3]x[0,4], open
// at y = 4 onto a 1.6 m corridor [0,12]x[4,5.6] (wall stubs of 0.4 m at the room's
// corners narrow the opening to 2.2 m); a second such room beside it, [3.1,6.1]x[0,4].
TEST(GridRoomsTest, RoomsOpenOntoACorridorAreFoundByTheirProminence) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({Ring2{{0, 0}, {12, 0}, {12, 5.6}, {0, 5.6}}});
  std::vector<Vec2> walls;
  for (double t = 0; t <= 12; t += 0.02) walls.insert(walls.end(), {{t, 0}, {t, 5.6}});
  for (double t = 0; t <= 5.6; t += 0.02) walls.insert(walls.end(), {{0, t}, {12, t}});
  for (double t = 0; t <= 4; t += 0.02) walls.insert(walls.end(), {{3.05, t}, {6.15, t}});
  for (double t = 0; t <= 0.4; t += 0.02)  // the stubs along y = 4
    walls.insert(walls.end(), {{t, 4}, {3.05 - t, 4}, {3.05 + t, 4}, {6.15 - t, 4}});
  // The rest of the strip below the corridor, x in [6.15, 12], is walled off.
  for (double t = 6.15; t <= 12; t += 0.02) walls.push_back({t, 4});
  g.MarkOccupied(walls);
  g.MarkWalls(walls);  // the high band sees them too
  g.UpdateTraversable();
  GridRoomsOptions o;
  o.door_width_m = 1.0;
  const std::vector<Room> rooms = GridRoomDetector(o, RoomsOptions{}).Run(g, {}, false);
  int first = 0, second = 0, corridor = 0;
  for (const Room& r : rooms) {
    first += PointInRing(r.polygon, {1.5, 2.0});
    second += PointInRing(r.polygon, {4.6, 2.0});
    corridor += PointInRing(r.polygon, {9.0, 4.8});
    EXPECT_FALSE(PointInRing(r.polygon, {1.5, 2.0}) && PointInRing(r.polygon, {4.6, 2.0}));
  }
  EXPECT_EQ(first, 1);
  EXPECT_EQ(second, 1);
  EXPECT_EQ(corridor, 1);
  o.min_prominence_m = 0.0;  // doors only: the two cubicles are not told apart
  bool together = false;
  for (const Room& r : GridRoomDetector(o, RoomsOptions{}).Run(g, {}, false))
    together |= PointInRing(r.polygon, {1.5, 2.0}) && PointInRing(r.polygon, {4.6, 2.0});
  EXPECT_TRUE(together);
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
  EXPECT_NEAR(online[0].area_m2, 20.0, 2.0);
  EXPECT_EQ(d.Run(g, {}, /*closed_only=*/true).size(), 2u) << "no window: both rooms";
  // The window around a robot, by grid_rooms.window_m.
  const Eigen::AlignedBox2d around = d.WindowAround({2.5, 2.0});
  EXPECT_NEAR(around.min().x(), 2.5 - GridRoomsOptions{}.window_m, 1e-9);
}

// Furniture (obstacles below the high room band) does not cut a room apart: a row of
// wardrobes across the middle of a 10 x 4 m room leaves a 0.8 m gap, narrower than a
// door, yet the room is one; judged by every obstacle, it would be two.
TEST(GridRoomsTest, FurnitureBelowTheRoomBandDoesNotSplitARoom) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({Ring2{{0, 0}, {10, 0}, {10, 4}, {0, 4}}});
  std::vector<Vec2> walls, furniture;
  for (double t = 0; t <= 10; t += 0.02) walls.insert(walls.end(), {{t, 0}, {t, 4}});
  for (double t = 0; t <= 4; t += 0.02) walls.insert(walls.end(), {{0, t}, {10, t}});
  for (double x = 4.8; x <= 5.4; x += 0.02)
    for (double y = 0.0; y <= 3.2; y += 0.02) furniture.push_back({x, y});
  g.MarkOccupied(walls);
  g.MarkWalls(walls);
  g.MarkOccupied(furniture);
  g.UpdateTraversable();
  GridRoomsOptions o;
  o.door_width_m = 1.0;
  EXPECT_EQ(GridRoomDetector(o, RoomsOptions{}).Run(g, {}, true).size(), 1u);
  o.walls_only = false;
  EXPECT_EQ(GridRoomDetector(o, RoomsOptions{}).Run(g, {}, true).size(), 2u);
}

// A 16 x 2 m corridor whose middle is narrowed to 1.5 m by a 2 m long niche wall (x in
// [7, 9], y in [1.5, 2]): the opening (0.75 m clearance) is wider than a door and each
// half's clearance peaks 0.25 m above it, so by prominence alone it is two rooms; both
// halves are long and thin there, so it is one corridor.
TEST(GridRoomsTest, ACorridorWhoseWidthChangesIsOneRoomAndTwoRoomsStayTwo) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({{{0, 0}, {16, 0}, {16, 2}, {9, 2}, {9, 1.5}, {7, 1.5}, {7, 2}, {0, 2}}});
  std::vector<Vec2> walls;
  for (double t = 0; t <= 16; t += 0.02) {
    walls.push_back({t, 0});
    walls.push_back(t >= 7 && t <= 9 ? Vec2(t, 1.5) : Vec2(t, 2));
  }
  for (double t = 0; t <= 2; t += 0.02) walls.insert(walls.end(), {{0, t}, {16, t}});
  for (double t = 1.5; t <= 2; t += 0.02) walls.insert(walls.end(), {{7, t}, {9, t}});
  g.MarkOccupied(walls);
  g.MarkWalls(walls);
  g.UpdateTraversable();
  GridRoomsOptions off;
  off.corridor_elongation = 0.0;
  EXPECT_EQ(GridRoomDetector(off, RoomsOptions{}).Run(g, {}, true).size(), 2u);
  const std::vector<Room> rooms = Detector().Run(g, {}, true);
  ASSERT_EQ(rooms.size(), 1u);
  EXPECT_TRUE(PointInRing(rooms[0].polygon, {3.0, 1.0}));
  EXPECT_TRUE(PointInRing(rooms[0].polygon, {13.0, 1.0}));
  // Two rooms joined by an opening wider than a door are not long and thin: still two.
  GridRoomsOptions wide_door;
  wide_door.door_width_m = 0.6;
  EXPECT_EQ(GridRoomDetector(wide_door, RoomsOptions{}).Run(TwoRoomsGrid(), {}, true).size(), 2u);
}

// A loop around both rooms of TwoRoomsGrid (as Algorithm 1 closes one across an aisle)
// holds two rooms for the watershed; a loop around one of them holds one.
TEST(GridRoomsTest, ALoopAroundTwoRoomsHoldsTwoAndALoopAroundOneHoldsOne) {
  const OccupancyGrid g = TwoRoomsGrid();
  EXPECT_EQ(Detector().RoomsInside(g, {{0, 0}, {10.1, 0}, {10.1, 4}, {0, 4}}), 2);
  EXPECT_EQ(Detector().RoomsInside(g, {{0, 0}, {5.05, 0}, {5.05, 4}, {0, 4}}), 1);
  // A loop around a corner of one room holds less than A_min: no room.
  EXPECT_EQ(Detector().RoomsInside(g, {{0, 0}, {1.5, 0}, {1.5, 1.5}, {0, 1.5}}), 0);
}

// Asked again about a loop whose free cells have not changed, the memo answers; once the
// cells inside change (the right room was half explored, now all of it), the watershed
// runs again and answers for the cells as they are.
TEST(GridRoomsTest, TheRoomsInsideALoopAreRememberedUntilItsCellsChange) {
  const Ring2 both = {{0, 0}, {10.1, 0}, {10.1, 4}, {0, 4}};
  RoomsInsideMemo memo;
  const OccupancyGrid half = TwoRoomsGrid(/*unexplored_right_half=*/true);
  const int first = Detector().RoomsInside(half, both, &memo);
  EXPECT_EQ(first, Detector().RoomsInside(half, both));
  EXPECT_EQ(memo.hits, 0u);
  EXPECT_EQ(Detector().RoomsInside(half, both, &memo), first);
  EXPECT_EQ(memo.hits, 1u);
  const OccupancyGrid whole = TwoRoomsGrid();
  EXPECT_EQ(Detector().RoomsInside(whole, both, &memo), 2);
  EXPECT_EQ(memo.hits, 1u) << "the cells changed: not an answer from the memo";
  EXPECT_EQ(Detector().RoomsInside(whole, {{0, 0}, {5.05, 0}, {5.05, 4}, {0, 4}}, &memo), 1);
}

// What the rooms leave out of the explored map is measured: nothing when both rooms are
// known, the right room's area when only the left one is.
TEST(GridRoomsTest, TheExploredAreaOutsideTheRoomsIsMeasured) {
  const OccupancyGrid g = TwoRoomsGrid();
  Room left, right;
  left.polygon = {{0, 0}, {5.05, 0}, {5.05, 4}, {0, 4}};
  right.polygon = {{5.05, 0}, {10.1, 0}, {10.1, 4}, {5.05, 4}};
  EXPECT_LT(ExploredAreaOutsideRoomsM2(g, {left, right}), 0.5);
  EXPECT_NEAR(ExploredAreaOutsideRoomsM2(g, {left}), 20.0, 1.0);
  EXPECT_NEAR(ExploredAreaOutsideRoomsM2(g, {}), 40.0, 1.5);
}

// A stretch of explored space between known rooms that is a room's size and wider than a
// door is a room at the end; a sliver along a room's edge is not, whatever its area.
TEST(GridRoomsTest, ARoomSizedStretchLeftBetweenKnownRoomsIsARoomAndASliverIsNot) {
  const OccupancyGrid g = TwoRoomsGrid();
  Room left, right_part;
  left.polygon = {{0, 0}, {5.05, 0}, {5.05, 4}, {0, 4}};
  // The right room known up to x = 8.6: 1.5 m x 3.9 m of its free space is in no room.
  right_part.polygon = {{5.05, 0}, {8.6, 0}, {8.6, 4}, {5.05, 4}};
  const std::vector<Room> found = Detector().LeftoverRooms(g, {left, right_part});
  ASSERT_EQ(found.size(), 1u);
  EXPECT_TRUE(PointInRing(found[0].polygon, {9.35, 2.0}));
  EXPECT_FALSE(PointInRing(found[0].polygon, {8.0, 2.0})) << "not into the known room";
  EXPECT_NEAR(found[0].area_m2, 1.45 * 3.9, 0.6);
  EXPECT_EQ(found[0].source, Room::Source::kGridFinal);
  // Known up to x = 9.5: a 0.55 m strip, above A_min = 1 m^2 here, but the robot's radius
  // (0.3 m) from its edge nowhere: a sliver, no passage.
  RoomsOptions small;
  small.min_area_m2 = 1.0;
  Room right_most = right_part;
  right_most.polygon = {{5.05, 0}, {9.5, 0}, {9.5, 4}, {5.05, 4}};
  const GridRoomDetector small_rooms(GridRoomsOptions{}, small);
  EXPECT_TRUE(small_rooms.LeftoverRooms(g, {left, right_most}).empty());
  EXPECT_EQ(small_rooms.LeftoverRooms(g, {left, right_part}).size(), 1u);
  // Known up to x = 9.2: a 0.8 m strip, narrower than a door (1 m) but a passage the
  // robot drives: a narrow corridor between rooms is a room.
  Room right_mid = right_part;
  right_mid.polygon = {{5.05, 0}, {9.2, 0}, {9.2, 4}, {5.05, 4}};
  const std::vector<Room> narrow = small_rooms.LeftoverRooms(g, {left, right_mid});
  ASSERT_EQ(narrow.size(), 1u);
  EXPECT_TRUE(PointInRing(narrow[0].polygon, {9.65, 2.0}));
  // Off: nothing.
  GridRoomsOptions off;
  off.leftover_rooms = false;
  EXPECT_TRUE(GridRoomDetector(off, RoomsOptions{}).LeftoverRooms(g, {left, right_part}).empty());
}

// The two rooms of TwoRoomsGrid, with a 1.2 x 0.6 m wardrobe in the left room's corner
// (x in [0, 1.2], y in [3.4, 4]) that reaches the high band: its faces are walls to the
// scans, and its inside was never seen.
OccupancyGrid TwoRoomsWithAWardrobe() {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({{{0, 0}, {5.05, 0}, {5.05, 4}, {1.2, 4}, {1.2, 3.4}, {0, 3.4}}});
  g.MarkExplored({{{5.05, 0}, {10.1, 0}, {10.1, 4}, {5.05, 4}}});
  std::vector<Vec2> walls;
  for (double t = 0; t <= 10.1; t += 0.02) walls.insert(walls.end(), {{t, 0}, {t, 4}});
  for (double t = 0; t <= 4; t += 0.02) {
    walls.insert(walls.end(), {{0, t}, {10.1, t}});
    if (t < 1.5 || t > 2.4) walls.push_back({5.05, t});
  }
  for (double t = 0; t <= 1.2; t += 0.02) walls.push_back({t, 3.4});
  for (double t = 3.4; t <= 4; t += 0.02) walls.push_back({1.2, t});
  g.MarkOccupied(walls);
  g.MarkWalls(walls);
  g.UpdateTraversable();
  return g;
}

TEST(GridRoomsTest, ARoomIsGrownOverTheWardrobeInItsCornerAndNotIntoTheNextRoom) {
  const OccupancyGrid g = TwoRoomsWithAWardrobe();
  Room left;  // as its free space bounds it: the wardrobe's corner cut out
  left.polygon = {{0.05, 0.05}, {5.0, 0.05}, {5.0, 3.95}, {1.15, 3.95}, {1.15, 3.35}, {0.05, 3.35}};
  left.area_m2 = std::abs(SignedArea(left.polygon));
  Room right;
  right.polygon = {{5.1, 0.05}, {10.05, 0.05}, {10.05, 3.95}, {5.1, 3.95}};
  right.area_m2 = std::abs(SignedArea(right.polygon));
  const double before_m2 = left.area_m2;
  Detector().GrowOverFurniture(g, {right}, &left);
  EXPECT_TRUE(PointInRing(left.polygon, {0.6, 3.7})) << "the wardrobe's footprint";
  // The whole room to its wall lines, the wardrobe's 0.72 m^2 with it.
  EXPECT_GT(left.area_m2, before_m2 + 0.6);
  EXPECT_NEAR(left.area_m2, 5.05 * 4.0, 0.4);
  EXPECT_FALSE(PointInRing(left.polygon, {5.6, 2.0})) << "the next room, through the door";
  EXPECT_LE(left.bbox.max().x(), 5.2);

  // Off: the room keeps its outline.
  GridRoomsOptions off;
  off.furniture_reach_m = 0.0;
  Room kept = right;
  GridRoomDetector(off, RoomsOptions{}).GrowOverFurniture(g, {}, &kept);
  EXPECT_EQ(kept.polygon, right.polygon);
}

// A grid with `explored` seen and walls along each segment (both bands see them, a return
// every 2 cm).
OccupancyGrid GridWithWalls(const std::vector<Ring2>& explored,
                            const std::vector<std::pair<Vec2, Vec2>>& segments) {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored(explored);
  std::vector<Vec2> walls;
  for (const auto& [a, b] : segments) {
    const int n = static_cast<int>(std::ceil((b - a).norm() / 0.02));
    for (int k = 0; k <= n; ++k) walls.push_back(a + (b - a) * (static_cast<double>(k) / n));
  }
  g.MarkOccupied(walls);
  g.MarkWalls(walls);
  g.UpdateTraversable();
  return g;
}
Room RoomOf(int id, const Ring2& polygon) {
  Room r;
  r.id = id;
  r.source = Room::Source::kGridClosed;
  SetRoomPolygon(polygon, std::abs(SignedArea(polygon)), &r);
  return r;
}

// A 2 m corridor, x in [0, 20], y in [4, 6], found online in two stretches (x = 9 cuts
// it); below it an open cubicle (x in [2, 5]) whose whole 3 m front is open onto it and a
// room behind a 0.9 m door (x in [10, 14]); at its east end a hall, 8 x 10 m, that the
// corridor opens into over its full width.
TEST(GridRoomsTest, TheStretchesOfOneCorridorAreMergedAndRoomsOpenOntoItAreNot) {
  const Ring2 west = {{0, 4}, {9, 4}, {9, 6}, {0, 6}}, east = {{9, 4}, {20, 4}, {20, 6}, {9, 6}};
  const Ring2 cubicle = {{2, 0}, {5, 0}, {5, 4}, {2, 4}}, office = {{10, 0}, {14, 0}, {14, 4}, {10, 4}};
  const Ring2 hall = {{20, 0}, {28, 0}, {28, 10}, {20, 10}};
  const OccupancyGrid g = GridWithWalls({west, east, cubicle, office, hall}, {
       {Vec2(0, 6), Vec2(20, 6)},  // the corridor's north wall
       {Vec2(0, 4), Vec2(0, 6)},  // its west end
       {Vec2(0, 4), Vec2(2, 4)},  // its south wall, open over the cubicle
       {Vec2(5, 4), Vec2(11.5, 4)},  // ... and a 0.9 m door into the office
       {Vec2(12.4, 4), Vec2(20, 4)},
       {Vec2(2, 0), Vec2(2, 4)},
       {Vec2(5, 0), Vec2(5, 4)},
       {Vec2(2, 0), Vec2(5, 0)},
       {Vec2(10, 0), Vec2(14, 0)},
       {Vec2(10, 0), Vec2(10, 4)},
       {Vec2(14, 0), Vec2(14, 4)},
       {Vec2(20, 0), Vec2(20, 4)},  // the hall, open at x = 20 over y in [4, 6]
       {Vec2(20, 6), Vec2(20, 10)},
       {Vec2(20, 0), Vec2(28, 0)},
       {Vec2(20, 10), Vec2(28, 10)},
       {Vec2(28, 0), Vec2(28, 10)},
  });
  const std::vector<Room> rooms = {RoomOf(0, west), RoomOf(1, cubicle), RoomOf(2, office),
                                   RoomOf(3, east), RoomOf(4, hall)};
  const std::vector<RoomMerge> merges = Detector().CorridorStretches(g, rooms);
  ASSERT_EQ(merges.size(), 1u);
  EXPECT_EQ(merges[0].rooms, (std::vector<int>{0, 3})) << "the lowest id first";
  EXPECT_NEAR(merges[0].opening_m, 2.0, 0.3);
  EXPECT_NEAR(merges[0].area_m2, 40.0, 3.0);
  EXPECT_TRUE(PointInRing(merges[0].polygon, {4.0, 5.0}));
  EXPECT_TRUE(PointInRing(merges[0].polygon, {15.0, 5.0}));
  for (const Vec2& p : {Vec2(3.5, 2.0), Vec2(12.0, 2.0), Vec2(24.0, 5.0)})
    EXPECT_FALSE(PointInRing(merges[0].polygon, p)) << p.transpose();
  // Merged already: nothing more to merge; off: nothing at all.
  std::vector<Room> after = rooms;
  after[3].merged_into = 0;
  SetRoomPolygon(merges[0].polygon, merges[0].area_m2, &after[0]);
  EXPECT_TRUE(Detector().CorridorStretches(g, after).empty());
  GridRoomsOptions off;
  off.merge_min_elongation = 0.0;
  EXPECT_TRUE(GridRoomDetector(off, RoomsOptions{}).CorridorStretches(g, rooms).empty());
}

// An office, 11 x 4 m, behind two 0.9 m doors 2 m apart onto a 2 m corridor found in
// two 30 m stretches: each door is an opening of its own, no wider than a door, so the office
// stays a room; the stretches are merged. (Ids differ from the rooms' places in the list.)
TEST(GridRoomsTest, ARoomWithTwoDoorsOntoACorridorIsNotMergedIntoIt) {
  const Ring2 west = {{0, 0}, {30, 0}, {30, 2}, {0, 2}}, east = {{30, 0}, {60, 0}, {60, 2}, {30, 2}};
  const Ring2 office = {{8, 2}, {19, 2}, {19, 6}, {8, 6}};
  const OccupancyGrid g = GridWithWalls({west, east, office}, {
       {Vec2(0, 0), Vec2(60, 0)},
       {Vec2(0, 0), Vec2(0, 2)},
       {Vec2(60, 0), Vec2(60, 2)},
       // Doors at x in [10, 10.9] and [12.9, 13.8]: taken together, one 3.7 m opening, which
       // the office's 44 m^2 (3 x 3.7^2 = 41) and clearance (2 m, under 1.2 x 1.85) pass.
       {Vec2(0, 2), Vec2(10, 2)},
       {Vec2(10.9, 2), Vec2(12.9, 2)},
       {Vec2(13.8, 2), Vec2(60, 2)},
       {Vec2(8, 2), Vec2(8, 6)},
       {Vec2(19, 2), Vec2(19, 6)},
       {Vec2(8, 6), Vec2(19, 6)},
  });
  const std::vector<Room> rooms = {RoomOf(7, office), RoomOf(5, east), RoomOf(3, west)};
  const std::vector<RoomMerge> merges = Detector().CorridorStretches(g, rooms);
  ASSERT_EQ(merges.size(), 1u);
  EXPECT_EQ(merges[0].rooms, (std::vector<int>{2, 1})) << "id 3 first, then id 5";
  EXPECT_NEAR(merges[0].opening_m, 2.0, 0.3);
  EXPECT_FALSE(PointInRing(merges[0].polygon, {13.5, 4.0})) << "the office is no corridor";
}

// A 2 m corridor around an 8 x 8 m block, found in four stretches: merged whole, it
// would close around the block (a room's polygon has no holes), so its smallest stretch
// stays a room of its own.
TEST(GridRoomsTest, ACorridorAroundABlockIsNotMergedIntoARing) {
  const Ring2 south = {{0, 0}, {12, 0}, {12, 2}, {0, 2}}, north = {{0, 10}, {12, 10}, {12, 12}, {0, 12}};
  const Ring2 west = {{0, 2}, {2, 2}, {2, 10}, {0, 10}}, east = {{10, 2}, {12, 2}, {12, 10}, {10, 10}};
  const OccupancyGrid g = GridWithWalls({south, north, west, east}, {
       {Vec2(0, 0), Vec2(12, 0)},
       {Vec2(0, 12), Vec2(12, 12)},
       {Vec2(0, 0), Vec2(0, 12)},
       {Vec2(12, 0), Vec2(12, 12)},
       {Vec2(2, 2), Vec2(10, 2)},
       {Vec2(2, 10), Vec2(10, 10)},
       {Vec2(2, 2), Vec2(2, 10)},
       {Vec2(10, 2), Vec2(10, 10)},
  });
  const std::vector<Room> ring = {RoomOf(0, south), RoomOf(1, west), RoomOf(2, north), RoomOf(3, east)};
  const std::vector<RoomMerge> merges = Detector().CorridorStretches(g, ring);
  ASSERT_EQ(merges.size(), 1u);
  ASSERT_EQ(merges[0].rooms.size(), 3u);
  EXPECT_FALSE(PointInRing(merges[0].polygon, {6.0, 6.0})) << "the block is in no corridor";
  // The west stretch, as small as the east one but with the lower index, is left out.
  EXPECT_EQ(merges[0].rooms, (std::vector<int>{0, 2, 3}));
  EXPECT_NEAR(merges[0].area_m2, 64.0, 3.0);  // the corridor's 80 m^2 less the west's 16
}

}  // namespace
}  // namespace roomex

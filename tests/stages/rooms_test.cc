#include "stages/rooms.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "stages/polygon.h"

namespace roomex {
namespace {

Segment2 S(double ax, double ay, double bx, double by) { return {{ax, ay}, {bx, by}}; }

// The four wall faces of [x0,x1]x[y0,y1] as a scanner sees them: each a little short of
// the corners. `door_lo/hi` cut a gap into the right-hand wall (x = x1).
std::vector<Segment2> RoomLines(double x0, double y0, double x1, double y1, double door_lo = -1,
                                double door_hi = -1) {
  const double g = 0.05;
  std::vector<Segment2> v = {S(x0 + g, y0, x1 - g, y0), S(x1 - g, y1, x0 + g, y1),
                             S(x0, y1 - g, x0, y0 + g)};
  if (door_lo < 0) {
    v.push_back(S(x1, y0 + g, x1, y1 - g));
  } else {
    v.push_back(S(x1, y0 + g, x1, door_lo));
    v.push_back(S(x1, door_hi, x1, y1 - g));
  }
  return v;
}

std::vector<Segment2> Concat(std::vector<Segment2> a, const std::vector<Segment2>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(RoomsTest, RectangleRoomIsOneRoomWithItsArea) {
  const auto rooms = RoomDetector(RoomsOptions{}).DetectAll(RoomLines(0, 0, 6, 4));
  ASSERT_EQ(rooms.size(), 1u);
  EXPECT_NEAR(rooms[0].area_m2, 24.0, 0.1);
  EXPECT_NEAR(rooms[0].bbox.min().x(), 0.0, 1e-9);
  EXPECT_NEAR(rooms[0].bbox.max().y(), 4.0, 1e-9);
  EXPECT_NEAR(rooms[0].cuboid.max().z(), 2.6, 1e-9);
  EXPECT_EQ(rooms[0].lines.size(), 4u);
}

TEST(RoomsTest, DoorNarrowerThanLambdaSeparatesTwoRooms) {
  // Room A [0,5]x[0,4], wall 0.12 m thick, room B [5.12,9]x[0,4]; a 0.9 m door.
  std::vector<Segment2> A = RoomLines(0, 0, 5, 4, 1.5, 2.4);
  // Room B's left wall is at x = 5.12 with the same door.
  std::vector<Segment2> B = {S(5.17, 0, 8.95, 0), S(9, 0.05, 9, 3.95), S(8.95, 4, 5.17, 4),
                             S(5.12, 3.95, 5.12, 2.4), S(5.12, 1.5, 5.12, 0.05)};
  const auto rooms = RoomDetector(RoomsOptions{}).DetectAll(Concat(A, B));
  ASSERT_EQ(rooms.size(), 2u);
  std::vector<double> areas = {rooms[0].area_m2, rooms[1].area_m2};
  std::sort(areas.begin(), areas.end());
  EXPECT_NEAR(areas[0], 3.88 * 4, 0.15);
  EXPECT_NEAR(areas[1], 20.0, 0.15);
  EXPECT_LT(IntersectionAreaM2(rooms[0].polygon, rooms[1].polygon), 0.01);
}

// The paper's Algorithm 1 alone (no collinear doors, the default): λ decides.
TEST(RoomsTest, DoorWiderThanLambdaDoesNotCloseTheRoom) {
  const RoomsOptions paper;
  const auto alone = RoomDetector(paper).DetectAll(RoomLines(0, 0, 5, 4, 1.2, 2.7));
  EXPECT_TRUE(alone.empty()) << "a 1.5 m gap is wider than the 1.0 m doorway length";
  RoomsOptions wide = paper;
  wide.doorway_m = 1.6;
  EXPECT_EQ(RoomDetector(wide).DetectAll(RoomLines(0, 0, 5, 4, 1.2, 2.7)).size(), 1u);
}

// A 1.6 m double door between two collinear stretches of wall: wider than λ (1.0 m), so
// Algorithm 1 alone cannot close the room; with collinear_door_m 2.0 it can, and a 2.5 m
// opening stays open.
TEST(RoomsTest, ADoubleDoorInAStraightWallClosesTheRoomWithCollinearDoors) {
  const auto door = RoomLines(0, 0, 5, 4, 1.2, 2.8);
  RoomsOptions o;
  EXPECT_TRUE(RoomDetector(o).DetectAll(door).empty()) << "off by default";
  o.collinear_door_m = 1.8;
  const auto rooms = RoomDetector(o).DetectAll(door);
  ASSERT_EQ(rooms.size(), 1u);
  EXPECT_NEAR(rooms[0].area_m2, 20.0, 0.1);
  EXPECT_EQ(rooms[0].lines.size(), 5u) << "the lines of A; the door is not one";
  EXPECT_TRUE(RoomDetector(o).DetectAll(RoomLines(0, 0, 5, 4, 0.75, 3.25)).empty())
      << "a 2.5 m opening is no door";
  // Only collinear stretches: a wall that ends 1.6 m short of a perpendicular wall leaves
  // the room open.
  std::vector<Segment2> offset = door;
  offset.back() = S(4.6, 2.8, 4.6, 3.95);  // the upper stretch 0.4 m inside the room
  EXPECT_TRUE(RoomDetector(o).DetectAll(offset).empty());
}

TEST(RoomsTest, SmallLoopIsRejectedByMinimumArea) {
  EXPECT_TRUE(RoomDetector(RoomsOptions{}).DetectAll(RoomLines(0, 0, 1.5, 1.5)).empty());
  RoomsOptions o;
  o.min_area_m2 = 2.0;
  EXPECT_EQ(RoomDetector(o).DetectAll(RoomLines(0, 0, 1.5, 1.5)).size(), 1u);
}

TEST(RoomsTest, OrderOfTheLinesDoesNotChangeTheRooms) {
  std::vector<Segment2> A = RoomLines(0, 0, 5, 4, 1.5, 2.4);
  const std::vector<Segment2> B = {S(5.17, 0, 8.95, 0), S(9, 0.05, 9, 3.95), S(8.95, 4, 5.17, 4),
                                   S(5.12, 3.95, 5.12, 2.4), S(5.12, 1.5, 5.12, 0.05)};
  A = Concat(A, B);
  const auto reference = RoomDetector(RoomsOptions{}).DetectAll(A);
  ASSERT_EQ(reference.size(), 2u);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    std::vector<Segment2> shuffled = A;
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    for (Segment2& s : shuffled)
      if (rng() % 2) std::swap(s.a, s.b);
    const auto rooms = RoomDetector(RoomsOptions{}).DetectAll(shuffled);
    ASSERT_EQ(rooms.size(), reference.size());
    for (std::size_t i = 0; i < rooms.size(); ++i) {
      EXPECT_NEAR(rooms[i].area_m2, reference[i].area_m2, 1e-9);
      EXPECT_NEAR(IntersectionAreaM2(rooms[i].polygon, reference[i].polygon), rooms[i].area_m2, 1e-6);
    }
  }
}

TEST(RoomsTest, LShapedRoomIsOneRoom) {
  // An L: [0,8]x[0,3] plus [5,8]x[3,7]: area 24 + 12.
  const std::vector<Segment2> A = {S(0.05, 0, 7.95, 0), S(8, 0.05, 8, 6.95), S(7.95, 7, 5.05, 7),
                                   S(5, 6.95, 5, 3.05), S(4.95, 3, 0.05, 3), S(0, 2.95, 0, 0.05)};
  const auto rooms = RoomDetector(RoomsOptions{}).DetectAll(A);
  ASSERT_EQ(rooms.size(), 1u);
  EXPECT_NEAR(rooms[0].area_m2, 36.0, 0.1);
  EXPECT_EQ(rooms[0].lines.size(), 6u);
}

TEST(RoomsTest, CorridorOpenAtBothEndsIsNotARoom) {
  const std::vector<Segment2> A = {S(0, 0, 10, 0), S(10, 2, 0, 2)};
  EXPECT_TRUE(RoomDetector(RoomsOptions{}).DetectAll(A).empty());
  // With short end walls leaving 1.5 m gaps it is still open.
  const std::vector<Segment2> B = {S(0, 0, 10, 0), S(10, 2, 0, 2), S(0, 2, 0, 1.75), S(10, 0, 10, 0.25)};
  EXPECT_TRUE(RoomDetector(RoomsOptions{}).DetectAll(B).empty());
}

TEST(RoomsTest, KnownRoomIsNotDetectedAgain) {
  const auto lines = RoomLines(0, 0, 6, 4);
  RoomDetector det{RoomsOptions{}};
  Room first;
  ASSERT_TRUE(det.Detect(lines, {}, &first));
  Room again;
  EXPECT_FALSE(det.Detect(lines, {first}, &again));
}

// A known room not made of these lines (a region of the grid, say) hides a loop only if
// the two share more than max_known_overlap of the smaller: a band across the room that
// is mostly inside it hides it; a longer band, mostly outside, does not.
TEST(RoomsTest, ALoopIsKnownOnlyWhereItSharesMostOfAKnownRoom) {
  const auto lines = RoomLines(0, 0, 6, 4);  // 24 m^2
  auto band = [](double x0, double x1) {
    Room r;
    r.polygon = {{x0, 1.5}, {x1, 1.5}, {x1, 2.5}, {x0, 2.5}};
    r.area_m2 = std::abs(SignedArea(r.polygon));
    for (const Vec2& v : r.polygon) r.bbox.extend(v);
    return r;
  };
  RoomDetector det{RoomsOptions{}};
  Room found;
  // [-1, 7] x [1.5, 2.5]: 6 of its 8 m^2 lie in the loop (0.75 of the smaller).
  EXPECT_FALSE(det.Detect(lines, {band(-1, 7)}, &found));
  // [-10, 16] x [1.5, 2.5]: 6 of 24 m^2 (0.25 of the smaller).
  ASSERT_TRUE(det.Detect(lines, {band(-10, 16)}, &found));
  EXPECT_NEAR(found.area_m2, 24.0, 0.1);
}

TEST(WallMapTest, TheSameWallSeenTwiceIsKeptOnce) {
  WallMap walls;
  walls.Add(S(0, 0, 3, 0.01));
  walls.Add(S(2.5, 0.02, 6, 0.0));    // overlaps and extends it
  walls.Add(S(6.1, 0.0, 8, 0.01));    // 0.1 m gap: the same wall
  walls.Add(S(9, 0, 10, 0));          // 1 m gap: a door, another line
  walls.Add(S(0, 0.3, 3, 0.3));       // parallel but 0.3 m off: another wall
  walls.Add(S(3, 0, 3, 4));           // perpendicular
  ASSERT_EQ(walls.lines().size(), 4u);
  EXPECT_NEAR(walls.lines()[0].a.x(), 0.0, 1e-9);
  EXPECT_NEAR(walls.lines()[0].b.x(), 8.0, 0.01);
}

TEST(WallMapTest, RoomsFromDuplicatedViewsAreTheSame) {
  // Each wall of the rectangle seen three times, in pieces, as from three scans.
  WallMap walls;
  for (int view = 0; view < 3; ++view)
    for (const Segment2& s : RoomLines(0, 0, 6, 4)) {
      const Vec2 d = s.b - s.a;
      walls.Add({s.a + 0.1 * view * d, s.a + (0.5 + 0.25 * view) * d});
      walls.Add({s.a + 0.4 * d, s.b});
    }
  EXPECT_EQ(walls.lines().size(), 4u);
  const auto rooms = RoomDetector(RoomsOptions{}).DetectAll(walls.lines());
  ASSERT_EQ(rooms.size(), 1u);
  EXPECT_NEAR(rooms[0].area_m2, 24.0, 0.1);
}

TEST(RoomsTest, RejectsBadOptions) {
  RoomsOptions o;
  o.doorway_m = 0;
  EXPECT_THROW(RoomDetector{o}, std::invalid_argument);
  RoomsOptions narrow;
  narrow.collinear_door_m = 0.5;  // not wider than λ
  EXPECT_THROW(RoomDetector{narrow}, std::invalid_argument);
}

// Online, Algorithm 1 looks only near the robot: a room 100 m away is not searched (its
// cost is not paid), one around the robot is found with its lines indexed into all of A.
TEST(RoomsTest, DetectNearLooksOnlyWithinItsWindowAndIndexesIntoA) {
  const std::vector<Segment2> far = RoomLines(100, 0, 106, 4);
  const std::vector<Segment2> A = Concat(far, RoomLines(0, 0, 6, 4));
  RoomsOptions o;
  o.window_m = 15.0;
  const RoomDetector detector(o);
  Room room;
  ASSERT_TRUE(detector.DetectNear(A, {}, {3.0, 2.0}, &room));
  EXPECT_NEAR(room.area_m2, 24.0, 0.1);
  EXPECT_LT(room.bbox.max().x(), 7.0) << "the room around the robot";
  ASSERT_EQ(room.lines.size(), 4u);
  for (int l : room.lines) EXPECT_GE(l, static_cast<int>(far.size())) << "an index into A";
  // With it known, nothing else lies within the window; the whole of A has the far room.
  Room other;
  EXPECT_FALSE(detector.DetectNear(A, {room}, {3.0, 2.0}, &other));
  EXPECT_TRUE(detector.Detect(A, {room}, &other));
  EXPECT_GT(other.bbox.min().x(), 99.0);
  // window_m 0 is all of A.
  o.window_m = 0.0;
  EXPECT_TRUE(RoomDetector(o).DetectNear(A, {room}, {3.0, 2.0}, &other));
}

}  // namespace
}  // namespace roomex

#include "pipeline/explorer.h"

#include <gtest/gtest.h>

#include <sys/resource.h>

#include <cmath>
#include <limits>
#include <map>

#include "pipeline/modes.h"
#include "tests/stages/synthetic.h"

namespace roomex {
namespace {

Scan ScanAt(const test::Walls& w, const Vec2& at, int id) {
  test::ScanSpec spec;
  spec.origin = at;
  spec.noise_sigma_m = 0.005;
  spec.seed = 11 + id;
  return test::SyntheticScan(w, spec, id);
}

// Drives the explorer with synthetic scans taken wherever it asks to go.
TEST(ExplorerTest, ExploresTwoRoomsJoinedByADoor) {
  const test::Walls w = test::TwoRoomsWithDoor(1.5, 2.5);
  // The 2D exploration of section 2 (the synthetic scans are walls only: a room's 3D
  // phase over them would see no floor or ceiling).
  PipelineOptions o;
  o.explore.mode = ExploreMode::k2d;
  Explorer ex{o};
  Vec2 at(2.0, 2.0);
  Decision d;
  int scans = 0;
  for (; scans < 10; ++scans) {
    d = ex.ProcessScan(ScanAt(w, at, scans));
    if (d.kind == Decision::Kind::kExplorationDone) break;
    at = d.goal.xy();
  }
  EXPECT_EQ(d.kind, Decision::Kind::kExplorationDone);
  EXPECT_LE(scans + 1, 5);
  EXPECT_GT(ex.scans().size(), 1) << "a second scan, beyond the door, was needed";
  EXPECT_NEAR(ex.exploration_polygon().AreaM2(), 36.0, 0.7);
  EXPECT_EQ(d.open_jump_edges, 0);
}

TEST(ExplorerTest, FirstDecisionLeadsTowardsTheDoor) {
  const test::Walls w = test::TwoRoomsWithDoor(1.5, 2.5);
  Explorer ex{PipelineOptions{}};
  const Decision d = ex.ProcessScan(ScanAt(w, {2.0, 2.0}, 0));
  ASSERT_EQ(d.kind, Decision::Kind::kGoal);
  ASSERT_GE(d.nbv2d.best, 0);
  // Candidates stand inside what was seen, in front of jump edges into room B.
  EXPECT_TRUE(ex.exploration_polygon().Contains(d.goal.xy()));
  EXPECT_GT(d.goal.x_m, 4.0);
  for (const char* stage : {"slice", "vectorize", "polygon", "grid", "plan", "nbv2d"})
    EXPECT_EQ(d.times_ms.count(stage), 1u) << stage;
}

TEST(ExplorerTest, NanAndEmptyScansAreNoOps) {
  const test::Walls w = test::RectangleRoom(6, 4);
  Explorer ex{PipelineOptions{}};
  ex.ProcessScan(ScanAt(w, {3, 2}, 0));
  const double area = ex.exploration_polygon().AreaM2();
  Scan nan_scan;
  nan_scan.id = 1;
  nan_scan.points_sensor.reset(new Cloud);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 100; ++i) nan_scan.points_sensor->push_back(pcl::PointXYZ(nan, nan, nan));
  nan_scan.T_world_sensor.translation() = Eigen::Vector3d(3, 2, 1);
  const Decision d1 = ex.ProcessScan(nan_scan);
  EXPECT_NE(d1.note.find("dropped 100 non-finite points"), std::string::npos) << d1.note;
  EXPECT_NE(d1.note.find("map unchanged"), std::string::npos);
  Scan empty;
  empty.id = 2;
  empty.points_sensor.reset(new Cloud);
  ex.ProcessScan(empty);
  EXPECT_DOUBLE_EQ(ex.exploration_polygon().AreaM2(), area);
  EXPECT_EQ(ex.scans().size(), 3) << "every scan is kept in the store";
}

TEST(ExplorerTest, UnreachableGoalIsNotChosenAgain) {
  const test::Walls w = test::TwoRoomsWithDoor(1.5, 2.5);
  Explorer ex{PipelineOptions{}};
  const Decision d = ex.ProcessScan(ScanAt(w, {2.0, 2.0}, 0));
  ASSERT_EQ(d.kind, Decision::Kind::kGoal);
  // The first scan leaves frontiers on both sides of the door: other goals exist.
  int others = 0;
  for (const Candidate& c : d.nbv2d.candidates)
    others += c.status == Candidate::Status::kOk && (c.position_world - d.goal.xy()).norm() > 0.3;
  ASSERT_GE(others, 1) << "the scene must offer a second goal for this test to mean anything";
  const Decision d2 = ex.GoalUnreachable(d.goal.xy());
  ASSERT_EQ(d2.kind, Decision::Kind::kGoal) << "another goal was left: " << d2.note;
  EXPECT_GT((d2.goal.xy() - d.goal.xy()).norm(), 0.3);
  // Giving up every goal in turn ends the exploration instead of looping.
  Decision last = d2;
  int replans = 0;
  while (last.kind == Decision::Kind::kGoal && replans < 50) {
    last = ex.GoalUnreachable(last.goal.xy());
    ++replans;
  }
  EXPECT_EQ(last.kind, Decision::Kind::kExplorationDone);
  EXPECT_LT(replans, 50);
}

// Scans from where `driver(i)` puts the robot for scan i (whatever the goal) until the
// explorer answers done or `max_scans` scans were taken; `*scans` counts the ones after
// the first.
template <typename Driver>
Decision ScanUntilDone(Explorer* ex, const test::Walls& w, Driver driver, int max_scans,
                       int* scans) {
  Decision d;
  for (*scans = 0; *scans < max_scans; ++*scans) {
    d = ex->ProcessScan(ScanAt(w, driver(*scans), *scans));
    if (d.kind == Decision::Kind::kExplorationDone) break;
  }
  return d;
}

// A faulty driver that never brings the robot to its goal (it scans where it stands):
// the explorer would choose the same goal forever. The loop guard gives each spot up
// after explore.max_goal_repeats choices, names it, and the exploration ends.
TEST(ExplorerEndTest, AGoalNeverReachedIsGivenUpAfterItsRepeats) {
  const test::Walls w = test::TwoRoomsWithDoor(1.5, 2.5);
  PipelineOptions o;
  o.explore.mode = ExploreMode::k2d;
  o.explore.stall_scans = 0;  // the loop guard alone
  Explorer ex{o};
  int scans = 0;
  const Decision d = ScanUntilDone(&ex, w, [](int) { return Vec2(2.0, 2.0); }, 100, &scans);
  EXPECT_EQ(d.kind, Decision::Kind::kExplorationDone);
  ASSERT_FALSE(ex.given_up().empty());
  for (const GivenUpGoal& g : ex.given_up())
    EXPECT_EQ(g.why.rfind("loop: chosen 4 times", 0), 0u) << g.why;
  // Each spot was tried max_goal_repeats times before it was given up.
  EXPECT_LE(scans, static_cast<int>(ex.given_up().size()) * o.explore.max_goal_repeats + 1);
}

// A loop between two goals: the driver shuttles between two spots short of every goal
// (say, a local planner that keeps turning back). The exploration ends all the same.
TEST(ExplorerEndTest, ALoopBetweenTwoGoalsEnds) {
  const test::Walls w = test::TwoRoomsWithDoor(1.5, 2.5);
  PipelineOptions o;
  o.explore.mode = ExploreMode::k2d;
  Explorer ex{o};
  const Vec2 spots[2] = {{1.5, 2.0}, {2.5, 2.0}};
  int scans = 0;
  const Decision d = ScanUntilDone(&ex, w, [&](int i) { return spots[i % 2]; }, 100, &scans);
  EXPECT_EQ(d.kind, Decision::Kind::kExplorationDone) << "still looping after 100 scans";
  EXPECT_LT(scans, 40);
  EXPECT_FALSE(ex.given_up().empty());
}

// A stall: scans on 2D goals that add nothing. With the loop guard out of the way, the
// stall guard gives up the frontiers left after explore.stall_scans such scans.
TEST(ExplorerEndTest, ScansThatAddNothingEndTheExplorationAsAStall) {
  const test::Walls w = test::TwoRoomsWithDoor(1.5, 2.5);
  PipelineOptions o;
  o.explore.mode = ExploreMode::k2d;
  o.explore.max_goal_repeats = 100;
  o.explore.stall_scans = 5;
  Explorer ex{o};
  int scans = 0;
  const Decision d = ScanUntilDone(&ex, w, [](int) { return Vec2(2.0, 2.0); }, 100, &scans);
  EXPECT_EQ(d.kind, Decision::Kind::kExplorationDone);
  EXPECT_EQ(scans, 5) << "the first scan, then five that added nothing";
  ASSERT_FALSE(ex.given_up().empty());
  EXPECT_EQ(ex.given_up().front().why.rfind("stall: 5 scans", 0), 0u) << ex.given_up().front().why;
  EXPECT_NE(d.note.find("given up"), std::string::npos) << d.note;
}

// A robot that does reach its goals is never stopped by either guard.
TEST(ExplorerEndTest, AnExplorationThatProgressesGivesNothingUp) {
  const test::Walls w = test::TwoRoomsWithDoor(1.5, 2.5);
  PipelineOptions o;
  o.explore.mode = ExploreMode::k2d;
  o.explore.max_goal_repeats = 1;
  o.explore.stall_scans = 1;
  o.explore.stall_min_area_m2 = 0.5;
  Explorer ex{o};
  Vec2 at(2.0, 2.0);
  Decision d;
  for (int scans = 0; scans < 10; ++scans) {
    d = ex.ProcessScan(ScanAt(w, at, scans));
    if (d.kind == Decision::Kind::kExplorationDone) break;
    at = d.goal.xy();
  }
  EXPECT_EQ(d.kind, Decision::Kind::kExplorationDone);
  EXPECT_NEAR(ex.exploration_polygon().AreaM2(), 36.0, 0.7);
  EXPECT_TRUE(ex.given_up().empty()) << ex.given_up().front().why;
}

// The run folder keeps each scan once (scans/*.pcd); the store then holds poses only and
// reads points back through the loader, writing nothing of its own.
TEST(ScanStoreTest, AStoreWithALoaderKeepsPosesOnlyAndReadsPointsBack) {
  const test::Walls w = test::RectangleRoom(6, 4);
  std::map<int, Cloud::Ptr> elsewhere;
  int loads = 0;
  ScanStore store([&](const Scan& meta) {
    ++loads;
    return elsewhere.at(meta.id);
  });
  for (int id = 0; id < 3; ++id) {
    const Scan s = ScanAt(w, {1.5 + id, 2.0}, id);
    elsewhere[id] = s.points_sensor;
    store.Add(s);
    EXPECT_EQ(store.Meta(id).points_sensor, nullptr) << "points are not held in memory";
  }
  EXPECT_TRUE(store.on_disk());
  EXPECT_EQ(loads, 0);
  const Scan back = store.Get(1);
  EXPECT_EQ(loads, 1);
  EXPECT_EQ(back.points_sensor->size(), elsewhere[1]->size());
  EXPECT_TRUE(back.T_world_sensor.isApprox(store.Meta(1).T_world_sensor));
}

long PeakRssKiB() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss;
}

// A pose far from the map (a bad pose from a driver) is refused whole: the map, the store
// and the grid stay as they were, and memory stays bounded.
TEST(ExplorerBoundsTest, AScanFarFromTheMapIsRefusedAndChangesNothing) {
  const test::Walls w = test::RectangleRoom(6, 4);
  Explorer ex{PipelineOptions{}};
  ex.ProcessScan(ScanAt(w, {3, 2}, 0));
  const double area = ex.exploration_polygon().AreaM2();
  const int width = ex.grid().width();
  for (const Vec2& far : {Vec2(1e6, 1e6), Vec2(5000, 0)}) {
    Scan s = ScanAt(w, {3, 2}, 1);
    s.T_world_sensor.translation().head<2>() = far;
    EXPECT_NE(ex.CheckScan(s), "");
    const Decision d = ex.ProcessScan(s);
    EXPECT_TRUE(d.scan_refused);
    EXPECT_NE(d.note.find("scan 1: its pose"), std::string::npos) << d.note;
    EXPECT_NE(d.note.find("grid.max_cells"), std::string::npos) << d.note;
  }
  Scan absurd = ScanAt(w, {3, 2}, 2);
  absurd.T_world_sensor.translation().x() = 1e300;
  EXPECT_NE(Explorer::CheckPose(absurd).find("beyond"), std::string::npos);
  EXPECT_TRUE(ex.ProcessScan(absurd).scan_refused);
  absurd.T_world_sensor.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(Explorer::CheckPose(absurd).find("not finite"), std::string::npos);
  EXPECT_DOUBLE_EQ(ex.exploration_polygon().AreaM2(), area);
  EXPECT_EQ(ex.grid().width(), width);
  EXPECT_EQ(ex.scans().size(), 1);
  EXPECT_LT(PeakRssKiB(), 1024L * 1024L);
}

// One spurious return 2.8 km away used to grow the grid to 40,000 x 40,000 cells.
TEST(ExplorerBoundsTest, AFarSpuriousReturnIsDroppedAndCounted) {
  const test::Walls w = test::RectangleRoom(6, 4);
  Explorer ex{PipelineOptions{}};
  Scan s = ScanAt(w, {3, 2}, 0);
  Cloud::Ptr with_outlier(new Cloud(*s.points_sensor));
  with_outlier->push_back(pcl::PointXYZ(2000.0f, 2000.0f, 0.0f));
  s.points_sensor = with_outlier;
  const Decision d = ex.ProcessScan(s);
  EXPECT_FALSE(d.scan_refused);
  EXPECT_EQ(d.far_points_dropped, 1);
  EXPECT_NE(d.note.find("dropped 1 returns beyond the sensor's range"), std::string::npos) << d.note;
  EXPECT_LT(ex.grid().width() * ex.grid().resolution_m(), 80.0);
  EXPECT_LT(PeakRssKiB(), 1024L * 1024L);
}

// An empty first scan is no reason to end the exploration (it used to answer "done").
TEST(ExplorerBoundsTest, AnEmptyFirstScanAsksForAnotherScan) {
  Explorer ex{PipelineOptions{}};
  Scan empty;
  empty.id = 0;
  empty.points_sensor.reset(new Cloud);
  empty.T_world_sensor.translation() = Eigen::Vector3d(1, 2, 1);
  const Decision d = ex.ProcessScan(empty);
  EXPECT_EQ(d.kind, Decision::Kind::kGoal);
  EXPECT_NE(d.note.find("nothing explored yet"), std::string::npos) << d.note;
  EXPECT_NEAR(d.goal.x_m, 1.0, 1e-9);
  // The next, real scan explores as usual.
  const test::Walls w = test::RectangleRoom(6, 4);
  ex.ProcessScan(ScanAt(w, {3, 2}, 1));
  EXPECT_GT(ex.exploration_polygon().AreaM2(), 10.0);
}

TEST(ExplorerTest, RejectsInconsistentOptions) {
  PipelineOptions o;
  o.nbv2d.candidate_distance_m = 0.2;  // must exceed the sensor's minimum range (0.3)
  EXPECT_THROW(Explorer{o}, std::invalid_argument);
}

// No default cuts a large building short: without a fixed max_scans the limit grows
// with the explored area (the office's 500 m^2 took ~50 scans; 7,000 m^2 may take 3,700),
// and bad areas cannot raise it past the ceiling.
TEST(ExploreOptionsTest, ByDefaultTheScanLimitGrowsWithTheExploredArea) {
  ExploreOptions o;
  EXPECT_EQ(o.max_scans, 0);
  EXPECT_EQ(o.ScanLimit(0.0), 200);
  EXPECT_EQ(o.ScanLimit(500.0), 450);
  EXPECT_EQ(o.ScanLimit(7000.0), 3700);
  EXPECT_EQ(o.ScanLimit(std::nan("")), 200);
  EXPECT_EQ(o.ScanLimit(-5.0), 200);
  EXPECT_EQ(o.ScanLimit(1e12), ExploreOptions::kMaxScansCeiling);
  o.max_scans = 50;  // a fixed limit stays fixed
  EXPECT_EQ(o.ScanLimit(7000.0), 50);
  o.max_scans = -1;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
}

// Rooms mode's decision with no frontier left, on a 30 x 6 m explored hall with the given
// known rooms (all waiting for their 3D phase, already grown) and the robot at (0.8, 3).
struct NoFrontierCase {
  PipelineOptions o;
  ExplorerState s{o, ScanStore()};
  NoFrontierCase() {
    s.grid.MarkExplored({{{0, 0}, {30, 0}, {30, 6}, {0, 6}}});
    s.grid.UpdateTraversable();
    s.robot_xy = Vec2(0.8, 3.0);
  }
  static Room RoomAt(int id, double x0) {
    Room r;
    r.id = id;
    r.polygon = {{x0, 0.5}, {x0 + 4, 0.5}, {x0 + 4, 5.5}, {x0, 5.5}};
    r.area_m2 = 20.0;
    for (const Vec2& v : r.polygon) r.bbox.extend(v);
    r.cuboid = Eigen::AlignedBox3d(Eigen::Vector3d(x0, 0.5, 0), Eigen::Vector3d(x0 + 4, 5.5, 2.5));
    return r;
  }
  bool Decide(Decision* d) {
    s.progress.resize(s.rooms.size());  // the new ones waiting (pending)
    s.rooms_grown = s.rooms.size();
    const Vectorize vectorize(o.vectorize);
    const RoomDetector rooms(o.rooms);
    const GridRoomDetector grid_rooms(o.grid_rooms, o.rooms);
    const Nbv3d nbv3d(o.nbv3d, o.sensor, o.body);
    const RoomEntry entry(o.room_entry);
    const ModeStages stages{o, vectorize, rooms, grid_rooms, nbv3d, entry};
    const DistanceField distances(s.grid, s.robot_xy, o.plan);
    return MakeModePolicy(ExploreMode::kRooms)->DecideWithoutFrontier(stages, distances, &s, d);
  }
};

// With no frontier left, rooms mode sends the robot into a room still waiting for its 3D
// phase: the one nearest to the robot, not the first found. Two rooms wait at the two
// ends of a 30 m hall; the robot stands at its west end, next to the room found second.
TEST(RoomsModeTest, TheWaitingRoomNearestToTheRobotIsEnteredFirst) {
  NoFrontierCase c;
  c.s.rooms = {NoFrontierCase::RoomAt(0, 25.0), NoFrontierCase::RoomAt(1, 1.0)};
  // Nothing changed since the last final pass: it does not run.
  c.s.final_walls_revision = c.s.walls.revision();
  c.s.final_area_m2 = c.s.ep.AreaM2();
  Decision d;
  ASSERT_TRUE(c.Decide(&d));
  EXPECT_EQ(d.kind, Decision::Kind::kGoal);
  EXPECT_NE(d.note.find("entering room 1 "), std::string::npos) << d.note;
  EXPECT_TRUE(c.s.rooms[1].bbox.contains(d.goal.xy())) << d.goal.xy().transpose();
  EXPECT_EQ(c.s.progress[1].entry_attempts, 1);
  EXPECT_EQ(c.s.progress[0].entry_attempts, 0);
}

// While a room waits, the final pass is deferred (EP barely changed since it last ran).
// When that room turns out not to be enterable, the deferred pass runs at once: the hall
// it finds becomes a room and is entered, rather than the exploration ending without it.
TEST(RoomsModeTest, ADeferredFinalPassRunsWhenNoWaitingRoomCanBeEntered) {
  NoFrontierCase c;
  c.s.rooms = {NoFrontierCase::RoomAt(0, 40.0)};  // beyond the map: no spot to enter
  c.s.final_walls_revision = c.s.walls.revision() + 1;  // A changed since the last pass
  c.s.final_area_m2 = c.s.ep.AreaM2();                  // EP did not
  Decision d;
  ASSERT_TRUE(c.Decide(&d)) << d.note;
  EXPECT_EQ(c.s.progress[0].status, RoomProgress::Status::kUnreachable);
  ASSERT_GE(c.s.rooms.size(), 2u) << "the pass found the hall";
  EXPECT_FALSE(d.new_rooms.empty());
  EXPECT_NE(d.note.find("entering room 1 "), std::string::npos) << d.note;
}

}  // namespace
}  // namespace roomex

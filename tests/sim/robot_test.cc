// Known-answer tests for the simulated robot (driving through two_rooms' 1 m door,
// refusing blocked and closed-off goals) and for the ground truth (RasterizeBand,
// ComputeGroundTruth's reachable area of box_room).
#include "sim/robot.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "sim/ground_truth.h"
#include "sim/world.h"
#include "stages/grid.h"
#include "stages/plan.h"

namespace roomex::sim {
namespace {


std::string WorldPath(const std::string& file) {
  return std::string(ROOMEX_SOURCE_DIR) + "/data/worlds/" + file;
}

std::string TempPath(const std::string& file) {
  std::string dir = ::testing::TempDir();
  if (!dir.empty() && dir.back() != '/') dir += '/';
  return dir + "roomex_robot_test_" + file;
}

World WriteAndLoad(const std::string& file, const std::string& yaml) {
  const std::string path = TempPath(file);
  {
    std::ofstream out(path);
    out << yaml;
  }
  return LoadYamlWorld(path);
}

// Every vertex of `path`, and points every 1 cm along its segments, lie on traversable
// cells of the robot's collision grid (farther than radius_m from every obstacle cell).
void ExpectClear(const Robot& robot, const std::vector<Vec2>& path, double radius_m) {
  const OccupancyGrid& g = robot.collision_grid();
  for (std::size_t i = 0; i < path.size(); ++i) {
    const CellIndex c = g.ToCell(path[i]);
    EXPECT_TRUE(g.Traversable(c)) << "vertex " << i << " (" << path[i].transpose() << ")";
    EXPECT_GT(g.DistanceToObstacleM(c), radius_m) << "vertex " << i;
  }
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Vec2 a = path[i - 1], b = path[i];
    const int n = static_cast<int>(std::ceil((b - a).norm() / 0.01)) + 1;
    for (int k = 0; k <= n; ++k) {
      const Vec2 p = a + (b - a) * (static_cast<double>(k) / n);
      ASSERT_TRUE(g.Traversable(g.ToCell(p))) << "segment " << i << " at " << p.transpose();
    }
  }
}

double PolylineLength(const std::vector<Vec2>& path) {
  double len = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) len += (path[i] - path[i - 1]).norm();
  return len;
}

TEST(RobotTest, DrivesThroughTheDoorIntoTheOtherRoom) {
  const World world = LoadYamlWorld(WorldPath("two_rooms.yaml"));
  const RobotOptions opt;
  Robot robot(world, opt);
  EXPECT_DOUBLE_EQ(robot.pose().x_m, 3.0);
  EXPECT_DOUBLE_EQ(robot.pose().y_m, 1.5);
  ASSERT_EQ(robot.trajectory().size(), 1u);
  EXPECT_EQ(robot.path_length_m(), 0.0);

  const Vec2 start(3.0, 1.5), goal1(7.0, 1.0);  // room A -> room B (x > 5)
  const Robot::MoveResult r1 = robot.DriveTo(goal1);
  ASSERT_EQ(r1.status, Robot::MoveStatus::kArrived) << ToString(r1.plan_status);
  EXPECT_EQ(r1.plan_status, PlanStatus::kOk);
  ASSERT_GE(r1.path_world.size(), 3u);  // not a straight line: it bends at the door
  EXPECT_NEAR((r1.path_world.front() - start).norm(), 0.0, 1e-12);
  EXPECT_NEAR((r1.path_world.back() - goal1).norm(), 0.0, 1e-12);
  const double straight = (goal1 - start).norm();
  EXPECT_GE(r1.length_m, straight);
  EXPECT_LE(r1.length_m, 1.5 * straight);
  EXPECT_NEAR(r1.length_m, PolylineLength(r1.path_world), 1e-9);
  // Via the door centre (5, 2): about 2.06 + 2.24 = 4.30 m.
  EXPECT_NEAR(r1.length_m, (Vec2(5, 2) - start).norm() + (goal1 - Vec2(5, 2)).norm(), 0.15);
  EXPECT_NEAR(robot.pose().x_m, goal1.x(), 1e-12);
  EXPECT_NEAR(robot.pose().y_m, goal1.y(), 1e-12);
  EXPECT_NEAR(robot.path_length_m(), r1.length_m, 1e-12);
  EXPECT_NEAR((robot.trajectory().back() - goal1).norm(), 0.0, 1e-12);
  EXPECT_NEAR((robot.trajectory().front() - start).norm(), 0.0, 1e-12);
  ExpectClear(robot, r1.path_world, opt.radius_m);

  // Geometry, independent of the grid: the path crosses the wall x = 5 inside the door
  // (y in [1.5, 2.5]) with the radius to both jambs (one cell of slack), and stays the
  // radius away from the outer walls' inner faces (x = 0.06 / 8.94, y = 0.06 / 3.94).
  int crossings = 0;
  for (std::size_t i = 1; i < r1.path_world.size(); ++i) {
    const Vec2 a = r1.path_world[i - 1], b = r1.path_world[i];
    if ((a.x() - 5.0) * (b.x() - 5.0) > 0.0) continue;
    const double y = a.y() + (b.y() - a.y()) * (5.0 - a.x()) / (b.x() - a.x());
    EXPECT_GE(y, 1.5 + opt.radius_m - opt.resolution_m) << "crossing at y = " << y;
    EXPECT_LE(y, 2.5 - opt.radius_m + opt.resolution_m) << "crossing at y = " << y;
    ++crossings;
  }
  EXPECT_EQ(crossings, 1);
  for (const Vec2& p : r1.path_world) {
    EXPECT_GE(p.x(), 0.06 + opt.radius_m - opt.resolution_m);
    EXPECT_LE(p.x(), 8.94 - opt.radius_m + opt.resolution_m);
    EXPECT_GE(p.y(), 0.06 + opt.radius_m - opt.resolution_m);
    EXPECT_LE(p.y(), 3.94 - opt.radius_m + opt.resolution_m);
  }

  // A second move, in the open inside room B: a straight 2 m drive towards +y.
  const Vec2 goal2(7.0, 3.0);
  const std::size_t traj_before = robot.trajectory().size();
  const Robot::MoveResult r2 = robot.DriveTo(goal2);
  ASSERT_EQ(r2.status, Robot::MoveStatus::kArrived) << ToString(r2.plan_status);
  EXPECT_NEAR(r2.length_m, 2.0, 1e-9);
  ASSERT_EQ(r2.path_world.size(), 2u);
  EXPECT_NEAR(robot.path_length_m(), r1.length_m + r2.length_m, 1e-9);
  EXPECT_NEAR(robot.pose().yaw_rad, kPi / 2, 1e-9);  // heading of the last segment
  EXPECT_NEAR((robot.trajectory().back() - goal2).norm(), 0.0, 1e-12);
  EXPECT_EQ(robot.trajectory().size(), traj_before + r2.path_world.size() - 1);
  ExpectClear(robot, r2.path_world, opt.radius_m);
  ExpectClear(robot, robot.trajectory(), opt.radius_m);
}

TEST(RobotTest, GoalInAWallOrWardrobeIsBlocked) {
  const World world = LoadYamlWorld(WorldPath("two_rooms.yaml"));
  Robot robot(world, RobotOptions());
  const Pose2 before = robot.pose();
  const Vec2 goals[] = {
      {5.0, 0.5},  // inside the middle wall, below the door
      {8.6, 3.0},  // the wardrobe's centre
      {0.0, 2.0},  // inside the outer wall
      {5.0, 1.4},  // in the middle wall, 0.1 m below the door's lower jamb
  };
  for (const Vec2& g : goals) {
    const Robot::MoveResult r = robot.DriveTo(g);
    EXPECT_EQ(r.status, Robot::MoveStatus::kUnreachable) << g.transpose();
    EXPECT_EQ(r.plan_status, PlanStatus::kGoalBlocked) << g.transpose();
    EXPECT_TRUE(r.path_world.empty());
    EXPECT_EQ(r.length_m, 0.0);
    EXPECT_EQ(robot.pose().x_m, before.x_m);
    EXPECT_EQ(robot.pose().y_m, before.y_m);
    EXPECT_EQ(robot.pose().yaw_rad, before.yaw_rad);
    EXPECT_EQ(robot.path_length_m(), 0.0);
    EXPECT_EQ(robot.trajectory().size(), 1u);
  }
  // Still able to move afterwards.
  EXPECT_EQ(robot.DriveTo({4.0, 1.5}).status, Robot::MoveStatus::kArrived);
}

TEST(RobotTest, ClosedRoomInsideARoomIsUnreachable) {
  // An 8 m x 6 m room holding a closed 3 m x 3 m room with no door.
  const World world = WriteAndLoad("closed.yaml", R"(name: closed
start: [1.5, 3.0, 0.0]
walls:
  - points: [[0, 0], [8, 0], [8, 6], [0, 6]]
    closed: true
  - points: [[4, 1.5], [7, 1.5], [7, 4.5], [4, 4.5]]
    closed: true
)");
  Robot robot(world, RobotOptions());
  const Robot::MoveResult r = robot.DriveTo({5.5, 3.0});  // the inner room's centre
  EXPECT_EQ(r.status, Robot::MoveStatus::kUnreachable);
  EXPECT_EQ(r.plan_status, PlanStatus::kNoPath);
  EXPECT_TRUE(r.path_world.empty());
  EXPECT_EQ(robot.pose().x_m, 1.5);
  EXPECT_EQ(robot.pose().y_m, 3.0);
  EXPECT_EQ(robot.path_length_m(), 0.0);
  // The inner room itself is free space (the goal is not blocked, just cut off) ...
  EXPECT_TRUE(robot.collision_grid().Traversable(robot.collision_grid().ToCell({5.5, 3.0})));
  // ... and the space around it is reachable: around the inner room to its far side.
  const Robot::MoveResult around = robot.DriveTo({7.5, 3.0});
  EXPECT_EQ(around.status, Robot::MoveStatus::kArrived) << ToString(around.plan_status);

  // Ground truth: only the outer room minus the inner room's footprint is reachable:
  // 7.88 x 5.88 - 3.12 x 3.12 = 36.6 m^2, less the cells the wall faces touch.
  const GroundTruth gt = ComputeGroundTruth(world, 1.0, 0.05, 0.02);
  const double expected = 7.88 * 5.88 - 3.12 * 3.12;
  EXPECT_NEAR(gt.reachable_free_area_m2, expected, 0.03 * expected);
  EXPECT_LE(gt.reachable_free_area_m2, expected + 1e-6);  // faces may fall on cell edges
}

TEST(RobotTest, DoorNarrowerThanTheRobotIsImpassable) {
  const std::string base = R"(start: [2.0, 2.0, 0.0]
walls:
  - points: [[0, 0], [8, 0], [8, 4], [0, 4]]
    closed: true
  - points: [[4, 0], [4, 4]]
doors:
)";
  RobotOptions opt;  // radius 0.3: needs a door wider than 0.6 m
  const Vec2 goal(6.0, 2.0);
  {
    const World narrow =
        WriteAndLoad("narrow.yaml", base + "  - {center: [4.0, 2.0], width_m: 0.5}\n");
    Robot robot(narrow, opt);
    const Robot::MoveResult r = robot.DriveTo(goal);
    EXPECT_EQ(r.status, Robot::MoveStatus::kUnreachable);
    EXPECT_EQ(r.plan_status, PlanStatus::kNoPath);
    EXPECT_EQ(robot.pose().x_m, 2.0);
    EXPECT_EQ(robot.pose().y_m, 2.0);
  }
  {  // Control: the same world with a 1 m door is passable.
    const World wide = WriteAndLoad("wide.yaml", base + "  - {center: [4.0, 2.0], width_m: 1.0}\n");
    Robot robot(wide, opt);
    const Robot::MoveResult r = robot.DriveTo(goal);
    EXPECT_EQ(r.status, Robot::MoveStatus::kArrived) << ToString(r.plan_status);
    EXPECT_NEAR(r.length_m, 4.0, 1e-9);  // straight through the door's centre
  }
  {  // A smaller robot (radius 0.2) fits through the 0.5 m door.
    const World narrow =
        WriteAndLoad("narrow2.yaml", base + "  - {center: [4.0, 2.0], width_m: 0.5}\n");
    RobotOptions small = opt;
    small.radius_m = 0.2;
    Robot robot(narrow, small);
    EXPECT_EQ(robot.DriveTo(goal).status, Robot::MoveStatus::kArrived);
  }
}

TEST(RobotTest, BoxRoomReachableAreaIsTheInnerArea) {
  const World world = LoadYamlWorld(WorldPath("box_room.yaml"));
  // box_room: walls on the rectangle [0, 6] x [0, 4], 0.12 m thick: inner faces at
  // x = 0.06, 5.94 and y = 0.06, 3.94.
  const double inner = (5.94 - 0.06) * (3.94 - 0.06);  // 22.8144 m^2
  const double res = 0.02;
  const GroundTruth gt = ComputeGroundTruth(world, 1.0, 0.05, res);
  EXPECT_NEAR(gt.reachable_free_area_m2, inner, 0.02 * inner);
  EXPECT_LE(gt.reachable_free_area_m2, inner + 1e-9);  // cells touching a face are occupied
  EXPECT_NEAR(gt.reachable_free_area_m2, gt.reachable_free_cells * res * res, 1e-9);

  // A start off the grid (far outside the building) gives nothing.
  World outside = world;
  outside.start.x_m = 50.0;
  outside.start.y_m = 50.0;
  const GroundTruth none = ComputeGroundTruth(outside, 1.0, 0.05, res);
  EXPECT_EQ(none.reachable_free_cells, 0);
  EXPECT_EQ(none.reachable_free_area_m2, 0.0);
}

TEST(RobotTest, RasterizeBandOfABox) {
  TriangleMesh mesh;
  mesh.AddBox({0.0, 0.0, 0.25}, {1.0, 1.0, 0.5}, 0.0);  // [-0.5, 0.5]^2 x [0, 0.5]
  GridOptions go;
  go.resolution_m = 0.05;
  go.robot_radius_m = 0.0;
  go.margin_m = 0.5;

  const OccupancyGrid above = RasterizeBand(mesh, 1.0, 1.5, go);
  EXPECT_EQ(above.CountFlag(OccupancyGrid::kOccupied), 0u);

  // A band through the sides only: the square's outline, hollow inside.
  const OccupancyGrid sides = RasterizeBand(mesh, 0.2, 0.3, go);
  EXPECT_GT(sides.CountFlag(OccupancyGrid::kOccupied), 0u);
  for (const Vec2& p : {Vec2(0.5, 0.0), Vec2(-0.5, 0.0), Vec2(0.0, 0.5), Vec2(0.0, -0.5)}) {
    const CellIndex c = sides.ToCell(p);
    bool near = false;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) near |= sides.Occupied({c.ix + dx, c.iy + dy});
    EXPECT_TRUE(near) << "side at " << p.transpose();
  }
  EXPECT_FALSE(sides.Occupied(sides.ToCell({0.0, 0.0})));
  EXPECT_FALSE(sides.Occupied(sides.ToCell({0.8, 0.0})));
  for (int iy = 0; iy < sides.height(); ++iy)
    for (int ix = 0; ix < sides.width(); ++ix) {
      if (!sides.Occupied({ix, iy})) continue;
      const Vec2 w = sides.ToWorld({ix, iy});
      const double linf = std::max(std::abs(w.x()), std::abs(w.y()));
      ASSERT_NEAR(linf, 0.5, go.resolution_m) << "occupied cell at " << w.transpose();
    }

  // A band through the top face: the whole footprint.
  const OccupancyGrid top = RasterizeBand(mesh, 0.4, 0.6, go);
  EXPECT_TRUE(top.Occupied(top.ToCell({0.0, 0.0})));
  EXPECT_TRUE(top.Occupied(top.ToCell({0.3, -0.3})));
  EXPECT_FALSE(top.Occupied(top.ToCell({0.8, 0.0})));
  // About 1 m^2 of 0.05 m cells (20 x 20), plus at most one ring of boundary cells.
  const std::size_t n = top.CountFlag(OccupancyGrid::kOccupied);
  EXPECT_GE(n, 400u);
  EXPECT_LE(n, 22u * 22u);

  // An empty mesh gives an empty grid.
  const OccupancyGrid empty = RasterizeBand(TriangleMesh(), 0.0, 1.0, go);
  EXPECT_EQ(empty.CountFlag(OccupancyGrid::kOccupied), 0u);
}

}  // namespace
}  // namespace roomex::sim

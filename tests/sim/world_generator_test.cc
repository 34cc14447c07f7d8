#include "sim/world_generator.h"

#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>
#include <string>

#include "sim/robot.h"
#include "sim/world.h"

namespace roomex::sim {
namespace {

World Load(const GeneratedFloor& floor, const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + name + ".yaml";
  std::ofstream(path) << floor.yaml;
  return World::LoadAny(path);
}

TEST(WorldGeneratorTest, TheSameSeedGivesTheSameFloorAndAnotherSeedAnother) {
  GeneratorOptions o;
  o.rooms = 16;
  o.seed = 7;
  const std::string a = GenerateOfficeFloor(o).yaml;
  EXPECT_EQ(a, GenerateOfficeFloor(o).yaml);
  o.seed = 8;
  EXPECT_NE(a, GenerateOfficeFloor(o).yaml);
}

// Every size asked for loads as a world whose true rooms are the N rooms plus the
// corridors and tile the floor: their areas add up to the floor's and no two overlap.
TEST(WorldGeneratorTest, TrueRoomsAreTheRoomsAskedForAndTileTheFloor) {
  for (const int n : {2, 5, 16, 64, 256}) {
    GeneratorOptions o;
    o.rooms = n;
    const GeneratedFloor floor = GenerateOfficeFloor(o);
    EXPECT_EQ(floor.rooms, n);
    const World world = Load(floor, "generated_" + std::to_string(n));
    ASSERT_EQ(static_cast<int>(world.rooms.size()), n + floor.corridors) << n;
    double area = 0.0;
    std::vector<Eigen::AlignedBox2d> boxes;
    for (const TrueRoom& r : world.rooms) {
      Eigen::AlignedBox2d b;
      for (const Vec2& v : r.polygon) b.extend(v);
      ASSERT_EQ(r.polygon.size(), 4u);  // boxes
      for (const Eigen::AlignedBox2d& other : boxes) {
        const Eigen::AlignedBox2d both = b.intersection(other);
        if (!both.isEmpty()) {
          EXPECT_LT(both.volume(), 1e-6) << n << " " << r.name;
        }
      }
      boxes.push_back(b);
      area += b.volume();
    }
    EXPECT_NEAR(area, floor.width_m * floor.height_m, 1e-3 * area) << n;
  }
  // 256 rooms: about 6,000 m^2 or more, as in the issue.
  GeneratorOptions big;
  big.rooms = 256;
  const GeneratedFloor floor = GenerateOfficeFloor(big);
  EXPECT_GT(floor.width_m * floor.height_m, 5000.0);
  EXPECT_LT(floor.width_m * floor.height_m, 10000.0);
  EXPECT_LT(std::max(floor.width_m, floor.height_m), 1.5 * std::min(floor.width_m, floor.height_m));
}

// The robot's body reaches every room from the start: doors are open, and furniture
// stands clear of them and of the way in.
TEST(WorldGeneratorTest, TheRobotCanDriveIntoEveryRoom) {
  for (const std::uint32_t seed : {1u, 2u, 3u}) {
    GeneratorOptions o;
    o.rooms = 16;
    o.seed = seed;
    o.hall_probability = 0.2;
    o.open_area_probability = 0.2;
    o.side_door_probability = 0.3;
    const World world = Load(GenerateOfficeFloor(o), "drive_" + std::to_string(seed));
    Robot robot(world, RobotOptions{});
    for (const TrueRoom& r : world.rooms) {
      Eigen::AlignedBox2d b;
      for (const Vec2& v : r.polygon) b.extend(v);
      // A spot in the room's front, where its door is (corridors: their middle).
      Vec2 goal = b.center();
      const bool office = r.name.rfind("corridor", 0) != 0 && r.name != "spine";
      if (office) {
        // The door is on the side of its corridor: try one side, then the other.
        goal.y() = b.max().y() - 0.8;
        if (robot.DriveTo(goal).status == Robot::MoveStatus::kArrived) continue;
        goal.y() = b.min().y() + 0.8;
      }
      EXPECT_EQ(robot.DriveTo(goal).status, Robot::MoveStatus::kArrived)
          << "seed " << seed << ": " << r.name << " at (" << goal.x() << ", " << goal.y() << ")";
    }
  }
}

TEST(WorldGeneratorTest, RejectsSizesOutsideItsBudget) {
  GeneratorOptions o;
  o.rooms = 1;
  EXPECT_THROW(GenerateOfficeFloor(o), std::invalid_argument);
  o.rooms = kMaxGeneratedRooms + 1;
  EXPECT_THROW(GenerateOfficeFloor(o), std::invalid_argument);
  o.rooms = 8;
  o.hall_probability = 1.5;
  EXPECT_THROW(GenerateOfficeFloor(o), std::invalid_argument);
}

}  // namespace
}  // namespace roomex::sim

// Known-answer tests for OctoMap worlds (.bt / .ot): a synthetic two-room map with its
// floor at z = 1.3 m, no ceiling, a door, a table and a hole in a wall to unknown space;
// and the bad files a loader meets (empty, truncated, text, no occupied leaf, deep garbage).
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <gtest/gtest.h>

#include "tests/sim/test_files.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include "sim/ground_truth.h"
#include "sim/robot.h"
#include "sim/scanner.h"
#include "sim/world.h"

namespace roomex::sim {
namespace {
using roomex::test::ErrorOf;
using roomex::test::WriteBytes;

constexpr double kRes = 0.1;       // voxel edge of the synthetic map
constexpr double kFloorZ = 1.3;    // its floor, in the file's frame
constexpr double kWallH = 2.5;     // its walls, above the floor

std::string TempPath(const std::string& file) {
  std::string dir = ::testing::TempDir();
  if (!dir.empty() && dir.back() != '/') dir += '/';
  // Per process: ctest runs each case in its own process, two at a time, and a case must
  // not read the file while another one rewrites it.
  dir += "roomex_octomap_test_" + std::to_string(::getpid()) + "/";
  std::filesystem::create_directories(dir);
  return dir + "roomex_octomap_test_" + file;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}




// Room A: x in [0, 6], y in [0, 4]; room B: x in [6.2, 9.2], y in [0, 4]; walls 0.2 m
// thick and kWallH high, a 1 m door (y in [1.5, 2.5], lintel at 2.1 m) between them, a
// table x in [1, 2], y in [2.5, 3.5], 0.75 m high, in room A. A 1 m hole in room A's
// south wall (x in [3, 4]) was seen through, but what lies beyond it is unknown. The
// floor slab is two voxels thick under z = kFloorZ; there is no ceiling: the free space
// ends at the walls' top and the sky above is unknown.
enum class Cell { kUnknown, kFree, kOccupied };
Cell Classify(double x, double y, double z_above_floor) {
  const bool in_a = x > 0.0 && x < 6.0 && y > 0.0 && y < 4.0;
  const bool in_b = x > 6.2 && x < 9.2 && y > 0.0 && y < 4.0;
  const bool in_door_gap = x > 6.0 && x < 6.2 && y > 1.5 && y < 2.5;
  const bool in_hole = x > 3.0 && x < 4.0 && y > -0.2 && y < 0.0;
  const bool in_footprint = x > -0.2 && x < 9.4 && y > -0.2 && y < 4.2;
  if (z_above_floor < 0.0) return in_footprint && z_above_floor > -0.2 ? Cell::kOccupied : Cell::kUnknown;
  if (z_above_floor > kWallH || !in_footprint) return Cell::kUnknown;
  if (in_a && x > 1.0 && x < 2.0 && y > 2.5 && y < 3.5 && z_above_floor < 0.75) return Cell::kOccupied;
  if (in_a || in_b || in_hole) return Cell::kFree;
  if (in_door_gap) return z_above_floor < 2.1 ? Cell::kFree : Cell::kOccupied;
  return Cell::kOccupied;  // a wall
}

template <typename Tree>
void FillTree(Tree* tree, bool with_occupied) {
  for (int i = -3; i < 96; ++i)
    for (int j = -3; j < 44; ++j)
      for (int k = -3; k < 27; ++k) {
        const double x = (i + 0.5) * kRes, y = (j + 0.5) * kRes, z = (k + 0.5) * kRes;
        const Cell c = Classify(x, y, z);
        if (c == Cell::kUnknown || (c == Cell::kOccupied && !with_occupied)) continue;
        tree->updateNode(octomap::point3d(static_cast<float>(x), static_cast<float>(y),
                                          static_cast<float>(z + kFloorZ)),
                         c == Cell::kOccupied);
      }
}

// The synthetic map, written once as .bt and once as .ot.
const std::string& TwoRoomsPath(const std::string& ext) {
  static const std::string bt = [] {
    octomap::OcTree tree(kRes);
    FillTree(&tree, true);
    const std::string path = TempPath("two_rooms.bt");
    EXPECT_TRUE(tree.writeBinary(path));
    return path;
  }();
  static const std::string ot = [] {
    octomap::OcTree tree(kRes);
    FillTree(&tree, true);
    const std::string path = TempPath("two_rooms.ot");
    EXPECT_TRUE(tree.write(path));
    return path;
  }();
  return ext == ".bt" ? bt : ot;
}

class OctoMapWorldFileTest : public ::testing::TestWithParam<std::string> {};

TEST_P(OctoMapWorldFileTest, MovesTheFloorToZeroAndFindsTheWallHeight) {
  const World world = World::LoadAny(TwoRoomsPath(GetParam()));
  EXPECT_EQ(world.name, "roomex_octomap_test_two_rooms");  // the file stem
  EXPECT_NEAR(world.wall_height_m, kWallH, 1e-6);
  const Eigen::AlignedBox3d b = world.mesh.Bounds();
  // The slab's top voxel layer is kept (its top at z = 0), the one under it dropped.
  EXPECT_NEAR(b.min().z(), -kRes, 1e-4);
  EXPECT_NEAR(b.max().z(), kWallH, 1e-4);
  EXPECT_NEAR(b.min().x(), -0.2, 1e-4);
  EXPECT_NEAR(b.max().x(), 9.4, 1e-4);
  EXPECT_FALSE(world.keep_out.empty());
  EXPECT_CONTAINS(world.note, "Floor at z = 1.30 m");
  EXPECT_CONTAINS(world.note, "walls 2.50 m high");
  // Merged runs: far fewer boxes than the occupied leaves.
  OctoMapWorldOptions unmerged;
  unmerged.merge_runs = false;
  const World leaves = LoadOctoMapWorld(TwoRoomsPath(GetParam()), unmerged);
  EXPECT_LT(2 * world.mesh.triangles.size(), leaves.mesh.triangles.size()) << world.note;
}

TEST_P(OctoMapWorldFileTest, StartsInTheOpenestSpotOfTheLargerRoom) {
  const World world = World::LoadAny(TwoRoomsPath(GetParam()));
  // Room A's most open spot, 2 m from its long walls, clear of the table and the door.
  EXPECT_NEAR(world.start.x_m, 4.0, 0.3) << world.note;
  EXPECT_NEAR(world.start.y_m, 2.0, 0.15) << world.note;
  EXPECT_FALSE(world.keep_out.Blocked(world.start.xy()));
}

TEST_P(OctoMapWorldFileTest, ScannerRaysHitWallsAndFloorAndReturnNothingFromTheSky) {
  const World world = World::LoadAny(TwoRoomsPath(GetParam()));
  SensorOptions sensor;
  Scanner scanner(world.mesh, sensor, 1);
  const Eigen::Vector3d o(4.0, 2.0, 1.0);
  EXPECT_NEAR(scanner.CastM(o, Eigen::Vector3d::UnitY(), 30.0), 2.0, 1e-3);   // north wall
  EXPECT_NEAR(scanner.CastM(o, -Eigen::Vector3d::UnitX(), 30.0), 4.0, 1e-3);  // west wall
  EXPECT_NEAR(scanner.CastM(o, -Eigen::Vector3d::UnitZ(), 30.0), 1.0, 1e-3);  // floor at 0
  // Up: no ceiling. Up at 45 deg over the 2.5 m north wall (it would meet it at 3 m).
  EXPECT_EQ(scanner.CastM(o, Eigen::Vector3d::UnitZ(), 30.0),
            std::numeric_limits<double>::infinity());
  EXPECT_EQ(scanner.CastM(o, Eigen::Vector3d(0, 1, 1).normalized(), 30.0),
            std::numeric_limits<double>::infinity());
  // Through the hole in the south wall: the unknown beyond holds nothing to hit.
  EXPECT_EQ(scanner.CastM({3.5, 2.0, 1.0}, -Eigen::Vector3d::UnitY(), 30.0),
            std::numeric_limits<double>::infinity());
}

TEST_P(OctoMapWorldFileTest, RobotDrivesThroughTheDoorButNotIntoTheUnknown) {
  const World world = World::LoadAny(TwoRoomsPath(GetParam()));
  EXPECT_TRUE(world.keep_out.Blocked({3.5, -1.0}));  // beyond the hole: unknown
  EXPECT_TRUE(world.keep_out.Blocked({3.5, -50.0}));  // beyond the map
  {
    Robot robot(world, RobotOptions{});
    // The hole is 1 m wide, wide enough for the body: only the unknown stops it.
    EXPECT_EQ(robot.DriveTo({3.5, -0.9}).status, Robot::MoveStatus::kUnreachable);
    EXPECT_EQ(robot.DriveTo({7.7, 2.0}).status, Robot::MoveStatus::kArrived);
  }
  // Ground truth agrees: what the robot can cover is the two rooms (24 + 12 m^2, less
  // the table's footprint and the rim its body cannot sweep), not the outside.
  Robot robot(world, RobotOptions{});
  const GroundTruth gt = ComputeGroundTruth(world, 1.0, 0.05, 0.02, &robot.collision_grid());
  EXPECT_GT(gt.reachable_free_area_m2, 32.0);
  EXPECT_LT(gt.reachable_free_area_m2, 36.0);
}

INSTANTIATE_TEST_SUITE_P(BinaryAndFull, OctoMapWorldFileTest, ::testing::Values(".bt", ".ot"),
                         [](const auto& info) { return info.param == ".bt" ? "Bt" : "Ot"; });

TEST(OctoMapWorldTest, BinaryAndFullFilesGiveTheSameWorld) {
  const World bt = World::LoadAny(TwoRoomsPath(".bt"));
  const World ot = World::LoadAny(TwoRoomsPath(".ot"));
  EXPECT_EQ(bt.mesh.triangles.size(), ot.mesh.triangles.size());
  EXPECT_EQ(bt.start.xy(), ot.start.xy());
  EXPECT_EQ(bt.keep_out.blocked, ot.keep_out.blocked);
}

TEST(OctoMapWorldTest, OtherWorldsHaveNoKeepOut) {
  World world;
  world.mesh.AddBox({0, 0, 1}, {1, 1, 2}, 0.0);
  EXPECT_TRUE(world.keep_out.empty());
  EXPECT_FALSE(world.keep_out.Blocked({100.0, 100.0}));
}

TEST(OctoMapWorldTest, BadFilesAreErrorsNamingTheFile) {
  const std::string empty = TempPath("empty.bt");
  WriteBytes(empty, "");
  std::string e = ErrorOf([&] { World::LoadAny(empty); });
  EXPECT_CONTAINS(e, empty);
  EXPECT_CONTAINS(e, "empty file");

  const std::string bytes = ReadBytes(TwoRoomsPath(".bt"));
  ASSERT_GT(bytes.size(), 200u);
  const std::string truncated = TempPath("truncated.bt");
  WriteBytes(truncated, bytes.substr(0, bytes.size() / 2));
  e = ErrorOf([&] { World::LoadAny(truncated); });
  EXPECT_CONTAINS(e, truncated);
  EXPECT_CONTAINS(e, "truncated");

  const std::string text = TempPath("text.bt");
  WriteBytes(text, "solid cube\n  facet normal 0 0 1\n");
  e = ErrorOf([&] { World::LoadAny(text); });
  EXPECT_CONTAINS(e, text);
  EXPECT_CONTAINS(e, "not an OctoMap file");

  const std::string missing = TempPath("no_such_file.ot");
  e = ErrorOf([&] { World::LoadAny(missing); });
  EXPECT_CONTAINS(e, missing);
  EXPECT_CONTAINS(e, "cannot open");

  // A map of free space only: nothing for the scanner to hit.
  octomap::OcTree free_only(kRes);
  FillTree(&free_only, false);
  const std::string no_occupied = TempPath("no_occupied.ot");
  ASSERT_TRUE(free_only.write(no_occupied));
  e = ErrorOf([&] { World::LoadAny(no_occupied); });
  EXPECT_CONTAINS(e, no_occupied);
  EXPECT_CONTAINS(e, "no occupied leaf");

  // A colour tree is an OctoMap, but not an occupancy OcTree.
  octomap::ColorOcTree color(kRes);
  color.updateNode(octomap::point3d(1.0f, 1.0f, 1.0f), true);
  const std::string colored = TempPath("color.ot");
  ASSERT_TRUE(color.write(colored));
  e = ErrorOf([&] { World::LoadAny(colored); });
  EXPECT_CONTAINS(e, colored);
  EXPECT_CONTAINS(e, "not an OcTree");
}

TEST(OctoMapWorldTest, GarbageNodeDataIsRejectedBeforeOctoMapReadsIt) {
  // Every child an inner node: OctoMap would recurse far past the tree's depth.
  const std::string deep = TempPath("deep.bt");
  WriteBytes(deep, "# Octomap OcTree binary file\nid OcTree\nsize 100000\nres 0.1\ndata\n" +
                       std::string(4096, '\xff'));
  std::string e = ErrorOf([&] { World::LoadAny(deep); });
  EXPECT_CONTAINS(e, deep);
  EXPECT_CONTAINS(e, "depth");

  // A node count the data does not hold.
  const std::string bytes = ReadBytes(TwoRoomsPath(".ot"));
  const std::size_t at = bytes.find("size ");
  ASSERT_NE(at, std::string::npos);
  const std::size_t eol = bytes.find('\n', at);
  const std::string wrong_size = TempPath("wrong_size.ot");
  WriteBytes(wrong_size, bytes.substr(0, at) + "size 7" + bytes.substr(eol));
  e = ErrorOf([&] { World::LoadAny(wrong_size); });
  EXPECT_CONTAINS(e, wrong_size);
  EXPECT_CONTAINS(e, "header");

  for (const char* res : {"nan", "-0.1", "0"}) {
    const std::string bad_res = TempPath("bad_res.bt");
    WriteBytes(bad_res, std::string("# Octomap OcTree binary file\nid OcTree\nsize 1\nres ") + res +
                            "\ndata\n\x01\x00");
    e = ErrorOf([&] { World::LoadAny(bad_res); });
    EXPECT_CONTAINS(e, bad_res);
    EXPECT_CONTAINS(e, "resolution");
  }
}

// The real map Debian ships with liboctomap-dev (FR-079, a corridor with offices).
TEST(OctoMapWorldTest, LoadsTheFreiburgCorridorMap) {
  const std::string path = "/usr/share/doc/liboctomap-dev/examples/data/geb079.bt";
  if (!std::ifstream(path)) GTEST_SKIP() << path << " is not installed";
  const auto t0 = std::chrono::steady_clock::now();
  const World world = World::LoadAny(path);
  const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << world.note << "\nload " << load_s << " s\n";
  EXPECT_EQ(world.name, "geb079");
  EXPECT_LT(world.mesh.triangles.size(), kMaxWorldTriangles / 4);
  EXPECT_GT(world.wall_height_m, 2.4);
  EXPECT_LT(world.wall_height_m, 3.0);
  SensorOptions sensor;
  Scanner scanner(world.mesh, sensor, 1);
  const Eigen::Vector3d o(world.start.x_m, world.start.y_m, sensor.mount_height_m);
  EXPECT_NEAR(scanner.CastM(o, -Eigen::Vector3d::UnitZ(), 30.0), sensor.mount_height_m, 0.1);
  const Robot robot(world, RobotOptions{});
  EXPECT_TRUE(robot.collision_grid().Traversable(robot.collision_grid().ToCell(world.start.xy())));
}

}  // namespace
}  // namespace roomex::sim

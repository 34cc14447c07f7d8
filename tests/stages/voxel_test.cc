#include "stages/voxel.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cmath>

#include <octomap/OcTree.h>

#include "stages/reach.h"
#include "tests/stages/synthetic.h"

namespace roomex {
namespace {

// Room [0.1,4.1] x [0.1,3.1] x [0,2.5]: walls and ceiling run through voxel centres
// (0.2 m voxels), so no return sits on a voxel face. The scanner stands at (2.1, 1.6).
test::BoxWorld BoxRoom() {
  test::BoxWorld w;
  w.room = Eigen::AlignedBox3d(Eigen::Vector3d(0.1, 0.1, 0), Eigen::Vector3d(4.1, 3.1, 2.5));
  return w;
}
Eigen::AlignedBox3d Cuboid(const test::BoxWorld& w, double margin = 0.4) {
  return Eigen::AlignedBox3d(
      Eigen::Vector3d(w.room.min().x() - margin, w.room.min().y() - margin, 0.0),
      Eigen::Vector3d(w.room.max().x() + margin, w.room.max().y() + margin,
                      w.room.max().z() + 0.3));
}
VoxelState At(const VoxelModel& m, double x, double y, double z) {
  VoxelIndex v;
  EXPECT_TRUE(m.Locate({x, y, z}, &v)) << x << " " << y << " " << z;
  return m.State(v);
}

TEST(VoxelModelTest, StartsUnseenOverTheWholeCuboid) {
  const test::BoxWorld w = BoxRoom();
  VoxelModel m(VoxelOptions{}, Cuboid(w));
  // [-0.3, 4.5] x [-0.3, 3.5] x [0, 2.8] at 0.2 m, rounded out to whole voxels:
  // [-0.4, 4.6) x [-0.4, 3.6) x [0, 2.8).
  EXPECT_EQ(m.dims().x(), 25);
  EXPECT_EQ(m.dims().y(), 20);
  EXPECT_EQ(m.dims().z(), 14);
  EXPECT_NEAR(m.bounds_world().min().x(), -0.4, 1e-6);
  EXPECT_NEAR(m.bounds_world().max().z(), 2.8, 1e-6);
  const VoxelModel::Counts c = m.CountInFootprint();
  EXPECT_EQ(c.unseen, 25 * 20 * 14);
  EXPECT_EQ(c.empty + c.occupied, 0);
}

TEST(VoxelModelTest, RayIntegrationOnABoxRoomGivesWallsOccupiedAndAirEmpty) {
  const test::BoxWorld w = BoxRoom();
  const SensorOptions sensor;  // -60..70 deg, 0.5 deg x 1 deg
  VoxelModel m(VoxelOptions{}, Cuboid(w));
  const Scan s = test::BoxWorldScan(w, {2.1, 1.6}, sensor);
  EXPECT_EQ(m.Integrate(s), static_cast<int>(s.points_sensor->size()));
  // Air between the scanner and the walls is empty.
  EXPECT_EQ(At(m, 1.1, 1.7, 1.1), VoxelState::kEmpty);
  EXPECT_EQ(At(m, 3.9, 1.7, 1.1), VoxelState::kEmpty);
  EXPECT_EQ(At(m, 2.1, 2.9, 1.9), VoxelState::kEmpty);
  // The walls' voxels (x = 4.1 in [4.0, 4.2)), the ceiling's (z = 2.5 in [2.4, 2.6)) and
  // the floor's (the lowest layer) are occupied.
  EXPECT_EQ(At(m, 4.1, 1.7, 1.1), VoxelState::kOccupied);
  EXPECT_EQ(At(m, 0.1, 1.7, 0.5), VoxelState::kOccupied);
  EXPECT_EQ(At(m, 3.3, 1.7, 2.5), VoxelState::kOccupied);
  EXPECT_EQ(At(m, 0.7, 0.7, 0.1), VoxelState::kOccupied);
  // Behind the walls nothing was seen; nor under the scanner (its lowest beam is at
  // -60 deg: it meets the floor 0.58 m away).
  EXPECT_EQ(At(m, 4.3, 1.7, 1.1), VoxelState::kUnseen);
  EXPECT_EQ(At(m, 2.1, 1.7, 0.1), VoxelState::kUnseen);
  // Every voxel in the room's interior away from the blind cone is empty.
  int wrong = 0, checked = 0;
  for (double z = 0.3; z < 2.4; z += 0.2)
    for (double y = 0.3; y < 3.0; y += 0.2)
      for (double x = 0.3; x < 4.0; x += 0.2) {
        const double horizontal = std::hypot(x - 2.1, y - 1.6);
        // The blind cones below -60 and above +70 degrees (with a voxel of slack).
        const double elevation = std::atan2(z - 1.0, horizontal) * 180.0 / M_PI;
        if (elevation < -55.0 || elevation > 65.0) continue;
        ++checked;
        const VoxelState st = At(m, x, y, z);
        wrong += st != VoxelState::kEmpty;
      }
  EXPECT_GT(checked, 1000);
  EXPECT_EQ(wrong, 0);
}

// After each scan only the voxels it updated are read back from the octree into the
// snapshot, not the whole cuboid: the snapshot must still be the octree's state in every
// voxel (a table in the room, so that scans from three spots disagree in places).
TEST(VoxelModelTest, TheSnapshotIsTheOctreesStateInEveryVoxelAfterEveryScan) {
  test::BoxWorld w = BoxRoom();
  w.solids.push_back(Eigen::AlignedBox3d(Eigen::Vector3d(1.3, 0.9, 0.0), Eigen::Vector3d(2.5, 1.5, 0.75)));
  const SensorOptions sensor;
  VoxelModel m(VoxelOptions{}, Cuboid(w));
  const octomap::OcTree& tree = m.octree();
  const Eigen::Vector3i dims = m.dims();
  int id = 0;
  for (const Vec2& xy : {Vec2(0.9, 0.7), Vec2(3.3, 2.4), Vec2(2.1, 2.5)}) {
    m.Integrate(test::BoxWorldScan(w, xy, sensor, id++));
    int wrong = 0, seen = 0;
    for (int z = 0; z < dims.z(); ++z)
      for (int y = 0; y < dims.y(); ++y)
        for (int x = 0; x < dims.x(); ++x) {
          const Eigen::Vector3d c = m.Center({x, y, z});
          const octomap::OcTreeNode* n = tree.search(c.x(), c.y(), c.z());
          const VoxelState expected = n == nullptr              ? VoxelState::kUnseen
                                      : tree.isNodeOccupied(n) ? VoxelState::kOccupied
                                                               : VoxelState::kEmpty;
          wrong += m.State(x, y, z) != expected;
          seen += expected != VoxelState::kUnseen;
        }
    EXPECT_EQ(wrong, 0) << "after scan " << id;
    EXPECT_GT(seen, 1000);
  }
}

TEST(VoxelModelTest, PruningTheOctreeCollapsesSettledAirAndKeepsEveryVoxelsValue) {
  test::BoxWorld w = BoxRoom();
  w.solids.push_back(Eigen::AlignedBox3d(Eigen::Vector3d(1.3, 0.9, 0.0), Eigen::Vector3d(2.5, 1.5, 0.75)));
  const SensorOptions sensor;
  VoxelModel kept(VoxelOptions{}, Cuboid(w)), pruned(VoxelOptions{}, Cuboid(w));
  int id = 0;
  for (int round = 0; round < 3; ++round)
    for (const Vec2& xy : {Vec2(0.9, 0.7), Vec2(3.3, 2.4), Vec2(2.1, 2.5), Vec2(3.4, 0.6)}) {
      const Scan scan = test::BoxWorldScan(w, xy, sensor, id++);
      kept.Integrate(scan);
      pruned.Integrate(scan);
      pruned.PruneOctree();  // scans after a prune expand the blocks they update
    }
  EXPECT_LT(pruned.octree_nodes(), kept.octree_nodes() * 0.8)
      << "air seen by twelve scans is settled at OctoMap's clamping bound";
  const octomap::OcTree& a = kept.octree();
  const octomap::OcTree& b = pruned.octree();
  const Eigen::Vector3i dims = kept.dims();
  int different = 0, compared = 0;
  for (int z = 0; z < dims.z(); ++z)
    for (int y = 0; y < dims.y(); ++y)
      for (int x = 0; x < dims.x(); ++x) {
        const Eigen::Vector3d c = kept.Center({x, y, z});
        const octomap::OcTreeNode* na = a.search(c.x(), c.y(), c.z());
        const octomap::OcTreeNode* nb = b.search(c.x(), c.y(), c.z());
        ++compared;
        different += (na == nullptr) != (nb == nullptr) ||
                     (na != nullptr && na->getLogOdds() != nb->getLogOdds()) ||
                     kept.State(x, y, z) != pruned.State(x, y, z);
      }
  EXPECT_EQ(different, 0) << "of " << compared << " voxels";
}

TEST(VoxelModelTest, EachSurfaceVoxelKeepsTheFinestSpacingAScanGaveIt) {
  const test::BoxWorld w = BoxRoom();
  const SensorOptions sensor;
  const double step = sensor.AngularStepRad();
  EXPECT_NEAR(step, 1.0 * M_PI / 180.0, 1e-12) << "the coarser of 0.5 and 1 degree";
  VoxelModel m(VoxelOptions{}, Cuboid(w));
  m.Integrate(test::BoxWorldScan(w, {2.1, 1.6}, sensor), step);
  VoxelIndex wall, floor_far, air;
  ASSERT_TRUE(m.Locate({4.1, 1.7, 1.1}, &wall));
  ASSERT_TRUE(m.Locate({0.5, 0.5, 0.05}, &floor_far));
  ASSERT_TRUE(m.Locate({2.1, 1.7, 1.5}, &air));
  // The wall at x = 4.1 faces the room (-x); the floor faces up.
  EXPECT_GT(m.SurfaceNormal(wall).dot(Eigen::Vector3d(-1, 0, 0)), 0.9);
  EXPECT_GT(m.SurfaceNormal(floor_far).dot(Eigen::Vector3d(0, 0, 1)), 0.7);
  EXPECT_TRUE(m.SurfaceNormal(air).isZero()) << "an empty voxel has no surface";
  // Seen square on from 2 m: spacing 2 m x 1 degree. The far floor is seen at a slant.
  const double wall_range = (m.Center(wall) - Eigen::Vector3d(2.1, 1.6, 1.0)).norm();
  EXPECT_NEAR(m.BestSpacingM(wall), wall_range * step, 0.2 * wall_range * step);
  EXPECT_GT(m.BestSpacingM(floor_far), 2.0 * m.BestSpacingM(wall));
  EXPECT_TRUE(std::isinf(m.BestSpacingM(air)));
  // A second scan close to the wall makes it finer; one far away never coarser.
  const double before = m.BestSpacingM(wall);
  m.Integrate(test::BoxWorldScan(w, {3.3, 1.6}, sensor), step);
  EXPECT_LT(m.BestSpacingM(wall), 0.7 * before);
  const double close = m.BestSpacingM(wall);
  m.Integrate(test::BoxWorldScan(w, {0.7, 1.6}, sensor), step);
  EXPECT_DOUBLE_EQ(m.BestSpacingM(wall), close);
  // Without the sensor's step nothing is recorded.
  VoxelModel plain(VoxelOptions{}, Cuboid(w));
  plain.Integrate(test::BoxWorldScan(w, {2.1, 1.6}, sensor));
  EXPECT_TRUE(std::isinf(plain.BestSpacingM(wall)));
}

TEST(VoxelModelTest, ClippedRaysDoNotLeaveTheCuboid) {
  const test::BoxWorld w = BoxRoom();
  // A cuboid over the left part only: rays to the right wall are clipped, not lost.
  VoxelModel m(VoxelOptions{}, Eigen::AlignedBox3d(Eigen::Vector3d(-0.4, -0.4, 0),
                                                   Eigen::Vector3d(3.0, 3.6, 2.8)));
  m.Integrate(test::BoxWorldScan(w, {1.1, 1.6}, SensorOptions{}));
  EXPECT_EQ(m.dims().x(), 17);
  EXPECT_EQ(At(m, 2.9, 1.7, 1.1), VoxelState::kEmpty);  // the last layer, cut by the face
  EXPECT_EQ(At(m, 0.3, 1.7, 1.1), VoxelState::kEmpty);
  EXPECT_EQ(At(m, 0.1, 1.7, 1.1), VoxelState::kOccupied);
  EXPECT_EQ(At(m, -0.1, 1.7, 1.1), VoxelState::kUnseen);
}

TEST(VoxelModelTest, FootprintLimitsWhatCounts) {
  const test::BoxWorld w = BoxRoom();
  const Ring2 left_half = {{0.1, 0.1}, {2.0, 0.1}, {2.0, 3.1}, {0.1, 3.1}};
  VoxelModel m(VoxelOptions{}, Cuboid(w), left_half);
  EXPECT_TRUE(m.InFootprint(3, 3));    // centre (0.3, 0.3)
  EXPECT_FALSE(m.InFootprint(15, 3));  // centre (2.7, 0.3)
  // Columns with centres x in {0.1 .. 1.9} and y in {0.3 .. 2.9} (y = 0.1 and 3.1 sit
  // on the ring's edge, and the even-odd test puts the lower edge inside).
  EXPECT_EQ(m.CountInFootprint().unseen, 10 * 15 * 14);
}

TEST(VoxelModelTest, ClearCylinderMarksTheRobotsOwnSpaceEmpty) {
  const test::BoxWorld w = BoxRoom();
  VoxelModel m(VoxelOptions{}, Cuboid(w));
  m.Integrate(test::BoxWorldScan(w, {2.1, 1.6}, SensorOptions{}));
  ASSERT_EQ(At(m, 2.1, 1.7, 0.3), VoxelState::kUnseen);
  m.ClearCylinder({2.1, 1.6}, 0.3, 0.2, 1.1);
  EXPECT_EQ(At(m, 2.1, 1.7, 0.3), VoxelState::kEmpty);
  EXPECT_EQ(At(m, 2.1, 1.7, 0.1), VoxelState::kUnseen);  // the floor layer is left alone  // the floor layer is left alone
}

// A table: top [1.5, 2.7] x [0.9, 1.7] x [0.7, 0.76] in the box room.
test::BoxWorld RoomWithTable() {
  test::BoxWorld w = BoxRoom();
  w.solids.emplace_back(Eigen::Vector3d(1.5, 0.9, 0.7), Eigen::Vector3d(2.7, 1.7, 0.76));
  return w;
}

TEST(BodyCheckTest, RejectsCandidatesInFurnitureAndInUnseenSpace) {
  const test::BoxWorld w = RoomWithTable();
  VoxelModel m(VoxelOptions{}, Cuboid(w));
  for (const Vec2& p : {Vec2(0.9, 2.5), Vec2(3.3, 2.5)}) {
    m.Integrate(test::BoxWorldScan(w, p, SensorOptions{}));
    m.ClearCylinder(p, 0.3, 0.2, 1.1);
  }
  const BodyCheck body(m, BodyOptions{});
  EXPECT_GT(body.obstacle_voxels(), 0);
  EXPECT_TRUE(body.Free({2.1, 2.5}));   // open floor between the table and the wall
  EXPECT_FALSE(body.Free({2.1, 1.3}));  // under the table: its top is in the body
  EXPECT_FALSE(body.Free({3.9, 1.6}));  // against the wall
  EXPECT_FALSE(body.Free({4.5, 1.6}));  // behind the wall: unseen counts as blocked
  // A box body rotated into the wall collides where the unrotated one does not.
  BodyOptions box;
  box.shape = BodyOptions::Shape::kBox;
  box.length_m = 1.6;
  box.width_m = 0.4;
  const BodyCheck box_body(m, box);
  EXPECT_TRUE(box_body.Free({2.9, 2.5}, 0.0));
  EXPECT_FALSE(box_body.Free({2.9, 2.5}, M_PI / 2));
}

// voxel.voxel_size_m: 0.01 was accepted, then took 5 GB: a cuboid over the voxel budget
// is refused before anything is allocated, and Grow changes nothing when it would be.
TEST(VoxelModelTest, ACuboidOverTheVoxelBudgetIsRefusedBeforeAllocating) {
  VoxelOptions fine;
  fine.voxel_size_m = 0.01;
  const Eigen::AlignedBox3d room(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(20, 15, 2.8));
  try {
    VoxelModel m(fine, room);
    FAIL() << "a " << VoxelModel::VoxelsToSpan(room, 0.01) << "-voxel model was built";
  } catch (const std::length_error& e) {
    EXPECT_NE(std::string(e.what()).find("voxel.max_voxels"), std::string::npos) << e.what();
  }
  VoxelModel m(VoxelOptions{}, Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0),
                                                   Eigen::Vector3d(4, 4, 2.8)));
  const Eigen::Vector3i dims = m.dims();
  EXPECT_THROW(m.Grow(Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0),
                                          Eigen::Vector3d(5000, 5000, 2.8))),
               std::length_error);
  EXPECT_EQ(m.dims(), dims);
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  EXPECT_LT(ru.ru_maxrss, 1024L * 1024L) << "peak RSS in KiB";
}

TEST(VoxelOptionsTest, RejectsBadValuesNamingTheField) {
  VoxelOptions o;
  o.voxel_size_m = 0.0;
  try {
    o.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("voxel.voxel_size_m"), std::string::npos);
  }
  BodyOptions b;
  b.floor_clearance_m = 2.0;
  EXPECT_THROW(b.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace roomex

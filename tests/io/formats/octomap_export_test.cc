#include "io/formats/octomap_export.h"

#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <iostream>
#include <memory>
#include <sstream>

#include "tests/stages/synthetic.h"

namespace roomex::io {
namespace {

// Room [0.1,4.1] x [0.1,3.1] x [0,2.5] (walls through voxel centres at 0.2 m), scanned
// once from (2.1, 1.6).
VoxelModel ScannedBoxRoom() {
  test::BoxWorld w;
  w.room = Eigen::AlignedBox3d(Eigen::Vector3d(0.1, 0.1, 0), Eigen::Vector3d(4.1, 3.1, 2.5));
  VoxelModel m(VoxelOptions{}, Eigen::AlignedBox3d(Eigen::Vector3d(-0.3, -0.3, 0.0),
                                                   Eigen::Vector3d(4.5, 3.5, 2.8)));
  m.Integrate(test::BoxWorldScan(w, {2.1, 1.6}, SensorOptions{}));
  return m;
}

TEST(OctomapExportTest, ColourTreeAndBinaryTreeReadBackWithTheSameStates) {
  const VoxelModel m = ScannedBoxRoom();
  const std::string ot = ::testing::TempDir() + "/room.ot";
  const std::string bt = ::testing::TempDir() + "/room.bt";
  const VoxelIndex candidate(10, 7, 5);
  ASSERT_EQ(m.State(candidate), VoxelState::kEmpty);
  WriteColorTree(ot, m, {candidate});
  WriteBinaryTree(bt, m);

  std::unique_ptr<octomap::AbstractOcTree> read(octomap::AbstractOcTree::read(ot));
  ASSERT_NE(read, nullptr);
  auto* color = dynamic_cast<octomap::ColorOcTree*>(read.get());
  ASSERT_NE(color, nullptr);
  octomap::OcTree binary(0.1);
  ASSERT_TRUE(binary.readBinary(bt));
  EXPECT_DOUBLE_EQ(binary.getResolution(), 0.2);
  int mismatches = 0;
  for (int z = 0; z < m.dims().z(); ++z)
    for (int y = 0; y < m.dims().y(); ++y)
      for (int x = 0; x < m.dims().x(); ++x) {
        const Eigen::Vector3d c = m.Center({x, y, z});
        const octomap::point3d p(c.x(), c.y(), c.z());
        const octomap::ColorOcTreeNode* n = color->search(p);
        ASSERT_NE(n, nullptr);
        const octomap::ColorOcTreeNode::Color col = n->getColor();
        const octomap::OcTreeNode* b = binary.search(p);
        switch (m.State({x, y, z})) {
          case VoxelState::kOccupied:
            mismatches += !(col.r == 220 && color->isNodeOccupied(n));
            mismatches += !(b != nullptr && binary.isNodeOccupied(b));
            break;
          case VoxelState::kEmpty: {
            const bool cand = VoxelIndex(x, y, z) == candidate;
            mismatches += !(col.b == (cand ? 230 : 255) && !color->isNodeOccupied(n));
            mismatches += !(b != nullptr && !binary.isNodeOccupied(b));
            break;
          }
          case VoxelState::kUnseen:
            mismatches += !(col.g == 200 && n->getOccupancy() == 0.5);
            mismatches += b != nullptr;
            break;
        }
      }
  EXPECT_EQ(mismatches, 0);
  // Alike neighbours (air, unseen space) are held as larger leaves, not one per voxel.
  const std::size_t voxels = static_cast<std::size_t>(m.dims().x()) * m.dims().y() * m.dims().z();
  EXPECT_LE(color->getNumLeafNodes(), voxels * 6 / 10) << voxels << " voxels";
}

// The building's .bt is written from the model's own tree, made maximum likelihood in
// place: the file is byte for byte the one the copying writer gives, and the model's
// states (its dense snapshot) are unchanged, so the colour tree written after is too.
TEST(OctomapExportTest, TheInPlaceBinaryTreeIsTheCopyingOnesFileAndLeavesTheStates) {
  const VoxelModel reference = ScannedBoxRoom();
  VoxelModel m = ScannedBoxRoom();
  const std::string copied = ::testing::TempDir() + "/copied.bt";
  const std::string in_place = ::testing::TempDir() + "/in_place.bt";
  WriteBinaryTree(copied, reference);
  const std::size_t nodes_before = m.octree().size();
  WriteBinaryTreeInPlace(in_place, &m);
  EXPECT_LT(m.octree().size(), nodes_before);  // pruned in place
  auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  ASSERT_GT(bytes(copied).size(), 100u);
  EXPECT_EQ(bytes(copied), bytes(in_place));
  int changed = 0;
  for (int z = 0; z < m.dims().z(); ++z)
    for (int y = 0; y < m.dims().y(); ++y)
      for (int x = 0; x < m.dims().x(); ++x) changed += m.State(x, y, z) != reference.State(x, y, z);
  EXPECT_EQ(changed, 0);
}

// The exports used to swap std::cout's buffer for null while OctoMap wrote (a data race
// with serve's network threads, and a dead stream after an exception). They must leave
// the console alone: same buffer, nothing printed, the stream still good.
TEST(OctomapExportTest, WritesNothingToTheConsoleAndLeavesCoutUntouched) {
  const VoxelModel m = ScannedBoxRoom();
  std::ostringstream captured;
  std::streambuf* original = std::cout.rdbuf(captured.rdbuf());
  // stderr at the file-descriptor level: OctoMap's own debug output is fprintf(stderr).
  const std::string err_path = ::testing::TempDir() + "/export_stderr.txt";
  std::fflush(stderr);
  const int saved_err = ::dup(2);
  const int err_fd = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ::dup2(err_fd, 2);
  WriteColorTree(::testing::TempDir() + "/quiet.ot", m);
  WriteBinaryTree(::testing::TempDir() + "/quiet.bt", m);
  std::fflush(stderr);
  ::dup2(saved_err, 2);
  ::close(saved_err);
  ::close(err_fd);
  std::streambuf* during = std::cout.rdbuf(original);
  EXPECT_EQ(during, captured.rdbuf());
  EXPECT_EQ(captured.str(), "");
  EXPECT_TRUE(std::cout.good());
  EXPECT_EQ(std::filesystem::file_size(err_path), 0u) << "the export printed on stderr";
  octomap::OcTree back(0.1);
  EXPECT_TRUE(back.readBinary(::testing::TempDir() + "/quiet.bt"));
}

TEST(OctomapExportTest, AFailedWriteNamesTheFileAndLeavesNoTemporary) {
  const VoxelModel m = ScannedBoxRoom();
  const std::string dir = ::testing::TempDir() + "/no_such_dir_for_export";
  std::filesystem::remove_all(dir);
  try {
    WriteBinaryTree(dir + "/room.bt", m);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/room.bt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir));
}

}  // namespace
}  // namespace roomex::io

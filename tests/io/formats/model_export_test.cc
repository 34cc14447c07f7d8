#include "io/formats/model_export.h"

#include "io/formats/pcd.h"
#include "io/formats/ply.h"

#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <filesystem>
#include <random>

namespace roomex::io {
namespace {

Cloud RandomCloud(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-20.f, 20.f);
  Cloud c;
  for (int i = 0; i < n; ++i) c.points.emplace_back(u(rng), u(rng), 0.1f * u(rng));
  c.width = static_cast<std::uint32_t>(c.size());
  c.height = 1;
  return c;
}

void ExpectSameCloud(const Cloud& a, const Cloud& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_FLOAT_EQ(a.points[i].x, b.points[i].x);
    EXPECT_FLOAT_EQ(a.points[i].y, b.points[i].y);
    EXPECT_FLOAT_EQ(a.points[i].z, b.points[i].z);
  }
}

TEST(ModelExportTest, DensePlyAndPcdReadBackWithTheSamePoints) {
  const Cloud cloud = RandomCloud(5000, 3);
  const std::string ply = ::testing::TempDir() + "/dense.ply";
  const std::string pcd = ::testing::TempDir() + "/dense.pcd";
  WriteCloudPly(ply, cloud);
  WriteCloudPcd(pcd, cloud);
  EXPECT_FALSE(std::filesystem::exists(ply + ".tmp"));
  EXPECT_FALSE(std::filesystem::exists(pcd + ".tmp"));
  // Read back by PCL (what a user's tools do) and by roomex's own readers.
  Cloud from_ply, from_pcd;
  ASSERT_EQ(pcl::io::loadPLYFile(ply, from_ply), 0);
  ASSERT_EQ(pcl::io::loadPCDFile(pcd, from_pcd), 0);
  ExpectSameCloud(cloud, from_ply);
  ExpectSameCloud(cloud, from_pcd);
  ExpectSameCloud(cloud, *ReadPly(ply).points);
  ExpectSameCloud(cloud, *ReadPcd(pcd).points_sensor);
  // The PLY is binary: 5000 points of 3 floats after a short header.
  EXPECT_LT(std::filesystem::file_size(ply), 5000u * 12u + 400u);
}

TEST(ModelExportTest, EmptyDenseModelIsAnErrorNamingTheFile) {
  try {
    WriteCloudPcd(::testing::TempDir() + "/empty.pcd", Cloud());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("empty.pcd"), std::string::npos);
  }
}

TEST(ModelExportTest, BuildingOccupancyHoldsEveryStoredScan) {
  // Two scans of one wall x = 2.1 from two places: both hit it; the air before it is
  // free in the plain tree and white in the colour tree.
  ScanStore store;
  for (int i = 0; i < 2; ++i) {
    Scan s;
    s.id = i;
    s.T_world_sensor.translation() = Eigen::Vector3d(0.1, 0.1 + i, 1.0);
    s.points_sensor = std::make_shared<Cloud>();
    for (double y = -0.5; y <= 0.5; y += 0.05)
      for (double z = -0.5; z <= 0.5; z += 0.05)
        s.points_sensor->points.emplace_back(2.0f, static_cast<float>(y), static_cast<float>(z));
    store.Add(s);
  }
  const std::string ot = ::testing::TempDir() + "/building.ot";
  const std::string bt = ::testing::TempDir() + "/building.bt";
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d(-1, -1, 0), Eigen::Vector3d(3, 3, 2));
  const BuildingModelInfo info = WriteBuildingOccupancy(store, VoxelOptions{}, bounds, ot, bt);
  EXPECT_GT(info.counts.occupied, 0);
  EXPECT_GT(info.counts.empty, 0);
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(bt));
  for (double y : {0.1, 1.1}) {
    const octomap::OcTreeNode* wall = tree.search(2.1, y, 1.0);
    ASSERT_NE(wall, nullptr) << y;
    EXPECT_TRUE(tree.isNodeOccupied(wall));
    const octomap::OcTreeNode* air = tree.search(1.1, y, 1.0);
    ASSERT_NE(air, nullptr);
    EXPECT_FALSE(tree.isNodeOccupied(air));
  }
  std::unique_ptr<octomap::AbstractOcTree> read(octomap::AbstractOcTree::read(ot));
  auto* color = dynamic_cast<octomap::ColorOcTree*>(read.get());
  ASSERT_NE(color, nullptr);
  const octomap::ColorOcTreeNode* wall = color->search(2.1, 0.1, 1.0);
  ASSERT_NE(wall, nullptr);
  EXPECT_EQ(wall->getColor().r, 220);
}

}  // namespace
}  // namespace roomex::io

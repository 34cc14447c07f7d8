// A run folder's scans/ is a recorded sequence: `roomex process` and `feed` read it back.
#include <gtest/gtest.h>

#include <filesystem>

#include "io/formats/pcd.h"
#include "io/formats/sequence.h"
#include "io/report/run_folder.h"
#include "tests/io/formats/format_test_util.h"

namespace roomex::io {
namespace {
namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / "roomex_run_folder_test" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

Cloud RandomCloud(int n, unsigned seed) { return test::RandomCloud(n, seed, 8.0f); }

Eigen::Isometry3d PoseAt(double x, double y, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(Eigen::Vector3d(x, y, 0.6));
  T.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  return T;
}

using test::ExpectContains;
using test::ExpectSameCloud;

TEST(RunFolderTest, ScansOfARunFolderReadBackAsASequenceWithTheSamePointsAndPoses) {
  const fs::path dir = FreshDir("readback");
  std::vector<Scan> written;
  {
    RunFolder folder(dir.string(), "");
    for (int i = 0; i < 4; ++i) {
      Scan s;
      s.id = i;
      s.stamp_s = i;
      s.T_world_sensor = PoseAt(1.0 + 2.345678 * i, -0.5 * i, 0.3 * i - 0.7);
      s.points_sensor.reset(new Cloud(RandomCloud(i == 2 ? 0 : 700 + i, 10 + i)));  // scan 2 empty
      folder.WriteScan(s);
      written.push_back(s);
    }
  }
  SequenceReader seq(dir.string());
  EXPECT_EQ(seq.scan_format(), ScanFormat::kPcd);
  EXPECT_EQ(seq.pose_source(), PoseSource::kKitti);
  EXPECT_EQ(seq.scan_dir(), (dir / "scans").string());
  ExpectContains(seq.pose_note(), "auto: kitti: " + (dir / "scans" / "poses.txt").string());
  ExpectContains(seq.pose_note(), "preferred to the PCD VIEWPOINTs");
  ASSERT_EQ(seq.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const std::optional<SequenceScan> s = seq.Next();
    ASSERT_TRUE(s.has_value());
    EXPECT_EQ(s->scan.id, i);
    EXPECT_EQ(s->scan.stamp_s, static_cast<double>(i));
    ExpectSameCloud(*s->scan.points_sensor, *written[i].points_sensor);
    // KittiPoseLine writes 9 significant digits.
    EXPECT_TRUE(s->scan.T_world_sensor.isApprox(written[i].T_world_sensor, 1e-8)) << i;
  }
  EXPECT_FALSE(seq.Next().has_value());
  // The VIEWPOINTs of the same files agree to float precision.
  SequenceOptions viewpoint;
  viewpoint.pose_source = PoseSource::kViewpoint;
  SequenceReader by_viewpoint(dir.string(), viewpoint);
  EXPECT_EQ(by_viewpoint.pose_note(), "viewpoint: the VIEWPOINT of each of the 4 PCD files");
  for (int i = 0; i < 4; ++i)
    EXPECT_TRUE(by_viewpoint.poses()[i].isApprox(written[i].T_world_sensor, 1e-6)) << i;
}

}  // namespace
}  // namespace roomex::io

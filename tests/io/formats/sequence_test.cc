#include "io/formats/sequence.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "io/formats/pcd.h"
#include "io/formats/ply.h"
#include "io/formats/poses.h"
#include "tests/io/formats/format_test_util.h"

namespace roomex::io {
namespace {
namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / "roomex_sequence_test" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

Cloud RandomCloud(int n, unsigned seed) { return test::RandomCloud(n, seed, 8.0f); }

Eigen::Isometry3d PoseAt(double x, double y, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(Eigen::Vector3d(x, y, 0.6));
  T.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  return T;
}

template <typename Fn>
std::string ErrorOf(Fn fn) {
  return test::ErrorOf<std::exception>(fn);
}

using test::ExpectContains;
using test::ExpectSameCloud;

TEST(SequenceTest, AutoTakesViewpointsWithoutAPoseFileInNaturalOrder) {
  const fs::path dir = FreshDir("viewpoints");
  // scan10 sorts after scan2 by value, not by text.
  WritePcd((dir / "scan10.pcd").string(), RandomCloud(50, 1), PoseAt(10, 0, 0), PcdDataFormat::kAscii);
  WritePcd((dir / "scan2.pcd").string(), RandomCloud(60, 2), PoseAt(2, 0, 0), PcdDataFormat::kBinaryCompressed);
  SequenceReader seq(dir.string());
  EXPECT_EQ(seq.pose_source(), PoseSource::kViewpoint);
  EXPECT_EQ(seq.pose_note(), "auto: viewpoint: the VIEWPOINT of each of the 2 PCD files (no pose "
                             "file beside the scans)");
  ASSERT_EQ(seq.ids(), (std::vector<int>{2, 10}));
  const SequenceScan first = seq.Read(0);
  EXPECT_EQ(first.scan.points_sensor->size(), 60u);
  EXPECT_NEAR(first.scan.T_world_sensor.translation().x(), 2.0, 1e-12);
  EXPECT_NEAR(seq.Read(1).scan.T_world_sensor.translation().x(), 10.0, 1e-12);
}

TEST(SequenceTest, IdentityViewpointsAreSaidToBeTakenAsRegistered) {
  const fs::path dir = FreshDir("identity");
  WritePcd((dir / "a1.pcd").string(), RandomCloud(5, 1), Eigen::Isometry3d::Identity(), PcdDataFormat::kBinary);
  WritePcd((dir / "a2.pcd").string(), RandomCloud(5, 2), Eigen::Isometry3d::Identity(), PcdDataFormat::kBinary);
  ExpectContains(SequenceReader(dir.string()).pose_note(), "every VIEWPOINT is the identity");
}

TEST(SequenceTest, PlyScansWithTumPosesTakeTheTumStamps) {
  const fs::path dir = FreshDir("ply_tum");
  std::vector<StampedPose> poses;
  for (int i = 0; i < 3; ++i) {
    WritePlyBinary((dir / ("cloud_" + std::to_string(i) + ".ply")).string(), RandomCloud(20 + i, i));
    poses.push_back({100.5 + i, PoseAt(i, 1, 0.1 * i)});
  }
  WriteTumPoses((dir / "groundtruth.txt").string(), poses);
  SequenceReader seq(dir.string());
  EXPECT_EQ(seq.scan_format(), ScanFormat::kPly);
  EXPECT_EQ(seq.pose_source(), PoseSource::kTum);
  for (int i = 0; i < 3; ++i) {
    const SequenceScan s = *seq.Next();
    EXPECT_EQ(s.scan.stamp_s, 100.5 + i);
    EXPECT_EQ(s.scan.points_sensor->size(), 20u + i);
    EXPECT_TRUE(s.scan.T_world_sensor.isApprox(poses[i].T_world_sensor, 1e-12));
  }
  // Asking for KITTI from a TUM file is refused with the reason.
  SequenceOptions kitti;
  kitti.pose_source = PoseSource::kKitti;
  EXPECT_EQ(ErrorOf([&] { SequenceReader(dir.string(), kitti); }),
            (dir / "groundtruth.txt").string() + ": not a KITTI pose file: 8 values on line 2 (TUM)");
}

TEST(SequenceBadInputTest, PoseFileWithFewerPosesThanScans) {
  const fs::path dir = FreshDir("few_poses");
  for (int i = 0; i < 3; ++i)
    WritePcd((dir / ("scan_00000" + std::to_string(i) + ".pcd")).string(), RandomCloud(5, i),
             Eigen::Isometry3d::Identity(), PcdDataFormat::kBinary);
  WriteKittiPoses((dir / "poses.txt").string(), {PoseAt(0, 0, 0), PoseAt(1, 0, 0)});
  EXPECT_EQ(ErrorOf([&] { SequenceReader(dir.string()); }),
            (dir / "poses.txt").string() + ": has 2 poses for 3 scans in " + dir.string() +
                " (too few); one pose per scan, in the scans' order");
}

TEST(SequenceBadInputTest, NonOrthonormalRotationInThePoseFile) {
  const fs::path dir = FreshDir("bad_rotation");
  WritePcd((dir / "s0.pcd").string(), RandomCloud(5, 0), Eigen::Isometry3d::Identity(), PcdDataFormat::kBinary);
  WriteText(dir / "poses.txt", "1 0 0 0 0 2 0 0 0 0 1 0\n");
  ExpectContains(ErrorOf([&] { SequenceReader(dir.string()); }),
                 (dir / "poses.txt").string() + ": line 1: rotation is not orthonormal");
}

TEST(SequenceBadInputTest, ABadScanNamesItsFileAndTheNextScanStillReads) {
  const fs::path dir = FreshDir("bad_scan");
  WritePcd((dir / "s0.pcd").string(), RandomCloud(5, 0), PoseAt(0, 0, 0), PcdDataFormat::kAscii);
  WritePcd((dir / "s1.pcd").string(), RandomCloud(5, 1), PoseAt(1, 0, 0), PcdDataFormat::kAscii);
  WritePcd((dir / "s2.pcd").string(), RandomCloud(5, 2), PoseAt(2, 0, 0), PcdDataFormat::kAscii);
  {  // Spoil one value of s1's body; its header stays valid.
    std::ifstream in(dir / "s1.pcd");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text.replace(text.rfind('\n', text.size() - 2) + 1, 1, "x");
    WriteText(dir / "s1.pcd", text);
  }
  SequenceReader seq(dir.string());
  ASSERT_TRUE(seq.Next().has_value());
  ExpectContains(ErrorOf([&] { seq.Next(); }), (dir / "s1.pcd").string() + ": line 16: value '");
  const std::optional<SequenceScan> s2 = seq.Next();
  ASSERT_TRUE(s2.has_value());
  EXPECT_EQ(s2->scan.id, 2);
}

TEST(SequenceTest, ThreeDtkSequencePrefersFramesAndAppliesTheFloorOffset) {
  const fs::path dir = FreshDir("3dtk");
  WriteText(dir / "scan000.3d", "0 0 100\n0 -50 200\n");
  WriteText(dir / "scan001.3d", "0 0 100\n");
  WriteText(dir / "scan000.pose", "0 0 0\n0 0 0\n");
  WriteText(dir / "scan001.pose", "0 0 100\n0 0 0\n");  // odometry: 1 m forward
  WriteText(dir / "scan000.frames", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 2\n");
  WriteText(dir / "scan001.frames", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 100 1 2\n"
                                    "1 0 0 0 0 1 0 0 0 0 1 0 0 0 120 1 1\n");  // registered: 1.2 m
  SequenceOptions options;
  options.world_z_offset_m = 0.5;
  SequenceReader seq(dir.string(), options);
  EXPECT_EQ(seq.scan_format(), ScanFormat::k3dtk);
  EXPECT_EQ(seq.pose_source(), PoseSource::k3dtk);
  EXPECT_EQ(seq.pose_note(), "auto: 3dtk: scanNNN.frames of all 2 scans (the last line, the final "
                             "registered pose)");
  EXPECT_EQ(seq.ids(), (std::vector<int>{0, 1}));
  const SequenceScan a = *seq.Next();
  ASSERT_EQ(a.scan.points_sensor->size(), 2u);
  EXPECT_FLOAT_EQ((*a.scan.points_sensor)[1].z, -0.5f);
  const SequenceScan b = *seq.Next();
  EXPECT_TRUE(b.scan.T_world_sensor.translation().isApprox(Eigen::Vector3d(1.2, 0, 0.5)));
  // Without every .frames, the .pose files are used, and the note says why.
  fs::remove(dir / "scan000.frames");
  SequenceReader odometry(dir.string());
  EXPECT_EQ(odometry.pose_note(), "auto: 3dtk: scanNNN.pose of all 2 scans (odometry; "
                                  "scan000.frames is missing, so no registered .frames)");
  EXPECT_TRUE(odometry.poses()[1].translation().isApprox(Eigen::Vector3d(1.0, 0, 0)));
}

TEST(SequenceBadInputTest, FoldersWithoutAUsableSequence) {
  const fs::path empty = FreshDir("empty");
  ExpectContains(ErrorOf([&] { SequenceReader(empty.string()); }), ": no scans (*.pcd, *.ply or scanNNN.3d)");
  const fs::path mixed = FreshDir("mixed");
  WritePcd((mixed / "a.pcd").string(), RandomCloud(3, 0), Eigen::Isometry3d::Identity(), PcdDataFormat::kBinary);
  WritePlyBinary((mixed / "b.ply").string(), RandomCloud(3, 1));
  ExpectContains(ErrorOf([&] { SequenceReader(mixed.string()); }),
                 "scans of more than one format (1 .pcd, 1 .ply, 0 .3d)");
  const fs::path ply = FreshDir("ply_alone");
  WritePlyBinary((ply / "b.ply").string(), RandomCloud(3, 1));
  ExpectContains(ErrorOf([&] { SequenceReader(ply.string()); }), "no pose source for PLY scans");
  SequenceOptions viewpoint;
  viewpoint.pose_source = PoseSource::kViewpoint;
  ExpectContains(ErrorOf([&] { SequenceReader(ply.string(), viewpoint); }),
                 "viewpoint poses need PCD scans, these are ply");
  const fs::path uos = FreshDir("uos_alone");
  WriteText(uos / "scan000.3d", "1 2 3\n");
  ExpectContains(ErrorOf([&] { SequenceReader(uos.string()); }),
                 ": no pose source: scan000.pose is missing and there is no poses.txt");
  ExpectContains(ErrorOf([&] { SequenceReader((uos / "nope").string()); }), "nope: not a folder");
}

TEST(SequenceTest, PoseSourceFlagAndOptions) {
  EXPECT_EQ(ParsePoseSource("auto"), PoseSource::kAuto);
  EXPECT_EQ(ParsePoseSource("3dtk"), PoseSource::k3dtk);
  EXPECT_EQ(ParsePoseSource("tum"), PoseSource::kTum);
  EXPECT_THROW(ParsePoseSource("odometry"), std::invalid_argument);
  SequenceOptions o;
  o.pose_source = PoseSource::kViewpoint;
  o.pose_file = "poses.txt";
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  o.pose_source = PoseSource::kKitti;
  EXPECT_NO_THROW(o.Validate());
  o.world_z_offset_m = std::nan("");
  EXPECT_THROW(o.Validate(), std::invalid_argument);
}

// A FIFO would block the reader, a link to /dev/zero never end, a link loop fail: such
// entries of a scan folder are listed as not files, never opened.
TEST(SequenceTest, FifosDeviceLinksAndLinkLoopsAreListedNotOpened) {
  const fs::path dir = FreshDir("not_files");
  WritePcd((dir / "scan0.pcd").string(), RandomCloud(50, 1), PoseAt(0, 0, 0), PcdDataFormat::kBinary);
  WritePcd((dir / "scan3.pcd").string(), RandomCloud(50, 2), PoseAt(1, 0, 0), PcdDataFormat::kBinary);
  ASSERT_EQ(::mkfifo((dir / "scan1.pcd").c_str(), 0644), 0);
  fs::create_symlink("/dev/zero", dir / "scan2.pcd");
  fs::create_symlink(dir / "scan4.pcd", dir / "scan5.pcd");
  fs::create_symlink(dir / "scan5.pcd", dir / "scan4.pcd");
  SequenceReader seq(dir.string());
  ASSERT_EQ(seq.size(), 2u);
  ASSERT_EQ(seq.not_files().size(), 4u);
  std::string all;
  for (const auto& n : seq.not_files()) all += n.reason + "\n";
  ExpectContains(all, (dir / "scan1.pcd").string() + ": a FIFO");
  ExpectContains(all, (dir / "scan2.pcd").string() + ": not a regular file");
  ExpectContains(all, (dir / "scan4.pcd").string() + ": cannot be read");
}

}  // namespace
}  // namespace roomex::io

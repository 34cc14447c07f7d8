#include "io/formats/poses.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iomanip>
#include <random>
#include <sstream>

#include "tests/io/formats/format_test_util.h"

namespace roomex::io {
namespace {

std::string WriteText(const std::string& name, const std::string& text) {
  return test::TempFile("roomex_poses_test", name, text);
}

// The FormatError of read(path) for a file `name` holding `text`, after its "<path>: ".
template <typename Reader>
std::string ErrorReading(Reader read, const std::string& name, const std::string& text) {
  const std::string path = WriteText(name, text);
  const std::string e = test::ErrorOf([&] { read(path); });
  return e.rfind(path + ": ", 0) == 0 ? e.substr(path.size() + 2) : "(no file name) " + e;
}

std::vector<Eigen::Isometry3d> RandomPoses(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Isometry3d> out;
  for (int i = 0; i < n; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    T.translation() = 30.0 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    out.push_back(T);
  }
  return out;
}

TEST(PosesTest, KittiRoundTripIsExact) {
  const std::vector<Eigen::Isometry3d> poses = RandomPoses(20, 1);
  const std::string path = WriteText("kitti.txt", "");
  WriteKittiPoses(path, poses);
  const std::vector<Eigen::Isometry3d> back = ReadKittiPoses(path);
  ASSERT_EQ(back.size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i)
    EXPECT_TRUE(back[i].matrix() == poses[i].matrix()) << i << "\n" << back[i].matrix();
  EXPECT_EQ(DetectPoseFileKind(path), PoseFileKind::kKitti);
}

TEST(PosesTest, TumRoundTrip) {
  std::vector<StampedPose> poses;
  double t = 1305031102.1758;
  for (const Eigen::Isometry3d& T : RandomPoses(10, 2)) poses.push_back({t += 0.25, T});
  const std::string path = WriteText("traj.tum", "");
  WriteTumPoses(path, poses);
  std::string why;
  EXPECT_EQ(DetectPoseFileKind(path, &why), PoseFileKind::kTum);
  EXPECT_EQ(why, "8 values on line 2 (TUM)");
  const std::vector<StampedPose> back = ReadTumPoses(path);
  ASSERT_EQ(back.size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(back[i].stamp_s, poses[i].stamp_s);
    EXPECT_TRUE(back[i].T_world_sensor.isApprox(poses[i].T_world_sensor, 1e-12)) << i;
  }
}

TEST(PosesTest, KittiLineIsRowMajorRotationAndTranslation) {
  // A 90 degree yaw and a translation (1, 2, 3).
  const std::string path = WriteText("yaw.txt", "# comment\n\n0 -1 0 1  1 0 0 2  0 0 1 3\n");
  const std::vector<Eigen::Isometry3d> p = ReadKittiPoses(path);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_TRUE((p[0] * Eigen::Vector3d(1, 0, 0)).isApprox(Eigen::Vector3d(1, 3, 3)));
}

TEST(PosesBadInputTest, NonOrthonormalRotation) {
  EXPECT_EQ(ErrorReading(ReadKittiPoses, "scaled.txt",
                         "1 0 0 0 0 1 0 0 0 0 1 0\n1.1 0 0 0 0 1 0 0 0 0 1 0\n"),
            "line 2: rotation is not orthonormal: max |R^T R - I| = 0.21 (tolerance 0.001)");
  EXPECT_EQ(ErrorReading(ReadKittiPoses, "mirror.txt", "1 0 0 0 0 1 0 0 0 0 -1 0\n"),
            "line 1: rotation has determinant < 0 (a reflection)");
  EXPECT_EQ(ErrorReading(ReadTumPoses, "quat.tum", "0 0 0 0 0 0 0 0.5\n"),
            "line 1: quaternion (qx qy qz qw) has norm 0.5, not 1");
}

TEST(PosesTest, SmallRoundingIsAcceptedAndRemoved) {
  // Six significant digits, as 3DTK writes: orthonormal to about 1e-6.
  Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  R = (R * 1e6).array().round() / 1e6;
  const Eigen::Matrix3d fixed = CheckRotation(R, "x");
  EXPECT_LT((fixed.transpose() * fixed - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((fixed - R).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(PosesBadInputTest, WrongCountsAndValues) {
  EXPECT_EQ(ErrorReading(ReadKittiPoses, "eleven.txt", "1 0 0 0 0 1 0 0 0 0 1\n"),
            "line 1: 11 values, expected 12 (KITTI: row-major 3x4 [R | t])");
  EXPECT_EQ(ErrorReading(ReadKittiPoses, "word.txt", "1 0 0 0 0 1 0 zero 0 0 1 0\n"),
            "line 1: value 'zero' is not a finite number");
  EXPECT_EQ(ErrorReading(ReadKittiPoses, "nan.txt", "1 0 0 nan 0 1 0 0 0 0 1 0\n"),
            "line 1: value 'nan' is not a finite number");
  EXPECT_EQ(ErrorReading(ReadTumPoses, "stamps.tum", "2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n"),
            "line 2: stamp 1 is not after the previous 2");
  std::string why;
  const std::string e = WriteText("five.txt", "1 2 3 4 5\n");
  EXPECT_EQ(DetectPoseFileKind(e, &why), PoseFileKind::kUnknown);
  EXPECT_EQ(why, "5 values on line 1, neither KITTI (12) nor TUM (8)");
}

// ---- 3DTK ----

TEST(Uos3dtkTest, PointAxesAndUnits) {
  // uos: x right, y up, z forward, cm. roomex: x forward, y left, z up, m.
  EXPECT_TRUE(UosPointToRoomex({0, 0, 100}).isApprox(Eigen::Vector3d(1, 0, 0)));   // forward
  EXPECT_TRUE(UosPointToRoomex({100, 0, 0}).isApprox(Eigen::Vector3d(0, -1, 0)));  // right
  EXPECT_TRUE(UosPointToRoomex({0, 100, 0}).isApprox(Eigen::Vector3d(0, 0, 1)));   // up
  EXPECT_TRUE(UosPointToRoomex({100, 50, 200}).isApprox(Eigen::Vector3d(2.0, -1.0, 0.5)));
}

TEST(Uos3dtkTest, KnownPointThroughAPoseFile) {
  // Scan pose: 10 cm right, 3 m forward, rotated θy = 90 degrees about 3DTK's up axis.
  // R = Ry(90°) takes the scan-local point (100, 50, 200) cm to (200, 50, -100); plus t it
  // is (210, 50, 200) cm in the uos world, i.e. roomex (2.0, -2.1, 0.5) m.
  const std::string path = WriteText("scan001.pose", "10 0 300\n0 90 0\n");
  const Eigen::Isometry3d T = Read3dtkPose(path);
  const Eigen::Vector3d p = T * UosPointToRoomex({100, 50, 200});
  EXPECT_TRUE(p.isApprox(Eigen::Vector3d(2.0, -2.1, 0.5), 1e-12)) << p.transpose();
  // A positive θy turns clockwise seen from above in the left-handed frame: a -90° yaw.
  EXPECT_TRUE(T.rotation().isApprox(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-12));
  EXPECT_TRUE(T.translation().isApprox(Eigen::Vector3d(3.0, -0.1, 0.0), 1e-12));
}

TEST(Uos3dtkTest, FramesAreColumnMajorAndTheLastLineCounts) {
  const Eigen::Matrix4d T = UosEulerToMatrix({-3.1, -7.5, 156.9}, {0.0237, -0.0149, -0.0098});
  std::ostringstream os;
  os << std::setprecision(17);
  os << "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 2\n";  // an early iteration: ignored
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) os << T(r, c) << " ";
  os << "1\n";
  const std::string frames = WriteText("scan001.frames", os.str());
  const std::string pose = WriteText("scan001b.pose", "-3.1 -7.5 156.9\n" +
                                                          std::to_string(0.0237 * 180 / M_PI) + " " +
                                                          std::to_string(-0.0149 * 180 / M_PI) + " " +
                                                          std::to_string(-0.0098 * 180 / M_PI) + "\n");
  const Eigen::Isometry3d a = Read3dtkFrames(frames), b = Read3dtkPose(pose);
  EXPECT_TRUE(a.isApprox(b, 1e-6)) << a.matrix() << "\n" << b.matrix();
  EXPECT_NEAR(a.translation().x(), 1.569, 1e-12);  // 156.9 cm forward
  EXPECT_NEAR(a.translation().z(), -0.075, 1e-12); // 7.5 cm down
  EXPECT_EQ(ErrorReading(Read3dtkFrames, "bad.frames",
                         "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 2\n1 0 0 0 0 1 0 0 0 0 1 0 5 5 5 0 2\n"),
            "line 2: last matrix row is (0 0 0 0), not (0 0 0 1): not a rigid transform");
  EXPECT_EQ(ErrorReading(Read3dtkFrames, "shear.frames", "1 0 0 0 0.5 1 0 0 0 0 1 0 0 0 0 1 2\n"),
            "line 1: rotation is not orthonormal: max |R^T R - I| = 0.5 (tolerance 0.001)");
  EXPECT_EQ(ErrorReading(Read3dtkPose, "short.pose", "1 2 3\n4 5\n"),
            "5 values, expected 6 (x y z in cm, then θx θy θz in degrees)");
}

TEST(Uos3dtkTest, ScanFileInCentimetres) {
  const std::string path = WriteText("scan007.3d", "3 x 1\n0 0 100\n100 0 0 42\nnan 0 0\n0 250 0\n");
  const UosScan s = Read3dtkScan(path);
  EXPECT_EQ(s.points_in_file, 4u);
  EXPECT_EQ(s.dropped_nonfinite, 1u);
  ASSERT_EQ(s.points_sensor->size(), 3u);
  EXPECT_FLOAT_EQ((*s.points_sensor)[0].x, 1.0f);
  EXPECT_FLOAT_EQ((*s.points_sensor)[1].y, -1.0f);
  EXPECT_FLOAT_EQ((*s.points_sensor)[2].z, 2.5f);
  EXPECT_EQ(ErrorReading(Read3dtkScan, "scan008.3d", "0 0 100\n1 2 three\n"),
            "line 2: value 'three' is not a number");
  EXPECT_EQ(ErrorReading(Read3dtkScan, "scan009.3d", "0 0 100\n1 2\n"),
            "line 2: 2 values, expected x y z (cm)");
}

}  // namespace
}  // namespace roomex::io

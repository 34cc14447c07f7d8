// Pose files of recorded scan sequences, all converted to roomex's world frame
// (right-handed, z up, metres; T_world_sensor maps sensor-frame points into the world).
//
// KITTI: one pose a line, 12 numbers: the row-major 3x4 matrix [R | t].
// TUM:   one pose a line, "t tx ty tz qx qy qz qw" (stamp in seconds, Hamilton quaternion
//        with w last); '#' lines are comments; stamps must increase.
//
// 3DTK (slam6d, "uos" format), conventions taken from 3DTK's source:
//  - Coordinates are LEFT-handed: x right, y up, z forward (the depth axis), centimetres.
//    roomex has x forward, y left, z up, metres. The conversion is the inverse of 3DTK's
//    own importer of right-handed metric data (ScanDataTransform_xyz in src/scanio/helper.cc:
//    x_uos = -100 y, y_uos = 100 z, z_uos = 100 x):
//        x = z_uos / 100,  y = -x_uos / 100,  z = y_uos / 100,
//    i.e. p = s P p_uos with s = 0.01 and P = [0 0 1; -1 0 0; 0 1 0] (det P = -1: the
//    reflection that changes the handedness).
//  - A 3DTK pose (R, t) maps scan-local to global uos coordinates, p_g = R p_l + t. The same
//    pose in roomex is T_world_sensor = [P R P^T | s P t]; P R P^T is a proper rotation.
//  - scanNNN.pose: "x y z" in cm on the first line, "θx θy θz" in DEGREES on the second;
//    R = Rx(θx) Ry(θy) Rz(θz) (EulerToMatrix4 in include/slam6d/globals.icc; readPoseHelper
//    converts the degrees to radians).
//  - scanNNN.frames: one line per registration step, 16 numbers of a 4x4 matrix in
//    COLUMN-major (OpenGL) order, then a code for the algorithm that produced it. The LAST
//    line is the final registered pose of the scan.
//  - scanNNN.3d: one point a line, "x y z" in cm (further columns such as reflectance are
//    ignored); an optional first line "W x H" gives the resolution.
// The origin of a 3DTK world is the first scan's sensor, not the floor (see
// SequenceOptions::world_z_offset_m).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "io/formats/pcd_header.h"  // FormatError
#include "stages/types.h"

namespace roomex::io {

// Largest entry of |R^T R - I| accepted for a rotation read from a file (3DTK writes six
// significant digits, TUM files often four decimals).
constexpr double kRotationTolerance = 1e-3;

// R made exactly orthonormal. Throws FormatError("<where>: rotation ...") when R is not a
// rotation within kRotationTolerance (or is a reflection, det < 0).
Eigen::Matrix3d CheckRotation(const Eigen::Matrix3d& R, const std::string& where);

struct StampedPose {
  double stamp_s = 0.0;                                             // seconds
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();
};

// Readers throw FormatError naming the file, the line and the value; std::runtime_error
// when the file cannot be read. Writers write 17 significant digits (exact round trip)
// through a temporary file and a rename.
std::vector<Eigen::Isometry3d> ReadKittiPoses(const std::string& path);
void WriteKittiPoses(const std::string& path, const std::vector<Eigen::Isometry3d>& poses);
std::vector<StampedPose> ReadTumPoses(const std::string& path);
void WriteTumPoses(const std::string& path, const std::vector<StampedPose>& poses);

enum class PoseFileKind { kKitti, kTum, kUnknown };
// Guesses the kind from the number of values on the first line that is neither empty nor
// a '#' comment: 12 is KITTI, 8 is TUM. `why` (optional) receives the reason.
PoseFileKind DetectPoseFileKind(const std::string& path, std::string* why = nullptr);

// ---- 3DTK (conventions above) ----
// A point in uos coordinates (cm, left-handed, y up) in roomex's frame (m, z up).
Eigen::Vector3d UosPointToRoomex(const Eigen::Vector3d& p_uos_cm);
// A uos pose (4x4, cm, left-handed) as a roomex T_world_sensor; `where` names the source
// in the error when the rotation is not one.
Eigen::Isometry3d UosPoseToRoomex(const Eigen::Matrix4d& T_uos, const std::string& where);
// 3DTK's EulerToMatrix4: translation in cm, angles in radians.
Eigen::Matrix4d UosEulerToMatrix(const Eigen::Vector3d& t_uos_cm, const Eigen::Vector3d& theta_rad);
// scanNNN.pose and scanNNN.frames (the last line) as roomex T_world_sensor.
Eigen::Isometry3d Read3dtkPose(const std::string& path);
Eigen::Isometry3d Read3dtkFrames(const std::string& path);

struct UosScan {
  Cloud::Ptr points_sensor;            // finite points in roomex's sensor frame (m)
  std::uint64_t points_in_file = 0;
  std::uint64_t dropped_nonfinite = 0;
};
// A scanNNN.3d file. Throws FormatError naming the line.
UosScan Read3dtkScan(const std::string& path);

// KITTI pose line: 12 numbers, row-major 3x4 [R | t], 17 significant digits.
std::string KittiPoseLine(const Eigen::Isometry3d& T);

}  // namespace roomex::io

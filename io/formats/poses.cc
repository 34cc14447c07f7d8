#include "io/formats/poses.h"

#include <Eigen/SVD>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "io/formats/atomic_file.h"

namespace roomex::io {
namespace {

[[noreturn]] void Fail(const std::string& where, const std::string& message) {
  throw FormatError(where + ": " + message);
}

std::string Slurp(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(path + ": cannot open: not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Calls fn(line_number, tokens) for every line that is neither empty nor a '#' comment,
// until fn returns false.
template <typename Fn>
void ForEachDataLine(const std::string& text, Fn fn) {
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::vector<std::string_view> toks =
        SplitBlanks(std::string_view(text).substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    if (toks.empty() || toks[0][0] == '#') continue;
    if (!fn(line_no, toks)) return;
  }
}

// As ForEachDataLine, with every token a finite number: fn(line_number, values).
template <typename Fn>
void ForEachNumberLine(const std::string& path, const std::string& text, Fn fn) {
  std::vector<double> values;
  ForEachDataLine(text, [&](int line_no, const std::vector<std::string_view>& toks) {
    values.resize(toks.size());
    for (std::size_t i = 0; i < toks.size(); ++i)
      if (!ParseNumberToken(toks[i], &values[i]) || !std::isfinite(values[i]))
        Fail(path, "line " + std::to_string(line_no) + ": value " + QuoteToken(toks[i]) +
                       " is not a finite number");
    fn(line_no, values);
    return true;
  });
}

std::string Where(const std::string& path, int line_no) {
  return path + ": line " + std::to_string(line_no);
}

void ExpectValues(const std::string& path, int line_no, const std::vector<double>& v,
                  std::size_t n, const char* what) {
  if (v.size() != n)
    Fail(Where(path, line_no), std::to_string(v.size()) + " values, expected " +
                                   std::to_string(n) + " (" + what + ")");
}

Eigen::Isometry3d MakePose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

// P of the header comment: roomex = s P uos.
Eigen::Matrix3d UosToRoomexAxes() {
  Eigen::Matrix3d P;
  P << 0, 0, 1, -1, 0, 0, 0, 1, 0;
  return P;
}

}  // namespace

Eigen::Matrix3d CheckRotation(const Eigen::Matrix3d& R, const std::string& where) {
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(err <= kRotationTolerance)) {
    std::ostringstream os;
    os << "rotation is not orthonormal: max |R^T R - I| = " << err << " (tolerance "
       << kRotationTolerance << ")";
    Fail(where, os.str());
  }
  if (R.determinant() < 0) Fail(where, "rotation has determinant < 0 (a reflection)");
  if (err <= 1e-12) return R;  // keep exact values exact
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

std::vector<Eigen::Isometry3d> ReadKittiPoses(const std::string& path) {
  std::vector<Eigen::Isometry3d> poses;
  ForEachNumberLine(path, Slurp(path), [&](int line_no, const std::vector<double>& v) {
    ExpectValues(path, line_no, v, 12, "KITTI: row-major 3x4 [R | t]");
    Eigen::Matrix3d R;
    R << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    poses.push_back(MakePose(CheckRotation(R, Where(path, line_no)), {v[3], v[7], v[11]}));
  });
  return poses;
}

void WriteKittiPoses(const std::string& path, const std::vector<Eigen::Isometry3d>& poses) {
  std::ostringstream os;
  os << std::setprecision(17);
  for (const Eigen::Isometry3d& T : poses) {
    const Eigen::Matrix<double, 3, 4> m = T.matrix().topRows<3>();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) os << (r || c ? " " : "") << m(r, c);
    os << "\n";
  }
  WriteFileAtomic(path, os.str());
}

std::vector<StampedPose> ReadTumPoses(const std::string& path) {
  std::vector<StampedPose> poses;
  ForEachNumberLine(path, Slurp(path), [&](int line_no, const std::vector<double>& v) {
    ExpectValues(path, line_no, v, 8, "TUM: t tx ty tz qx qy qz qw");
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > kRotationTolerance) {
      std::ostringstream os;
      os << "quaternion (qx qy qz qw) has norm " << q.norm() << ", not 1";
      Fail(Where(path, line_no), os.str());
    }
    if (!poses.empty() && !(v[0] > poses.back().stamp_s)) {
      std::ostringstream os;
      os << std::setprecision(17) << "stamp " << v[0] << " is not after the previous "
         << poses.back().stamp_s;
      Fail(Where(path, line_no), os.str());
    }
    StampedPose p;
    p.stamp_s = v[0];
    p.T_world_sensor = MakePose(q.normalized().toRotationMatrix(), {v[1], v[2], v[3]});
    poses.push_back(p);
  });
  return poses;
}

void WriteTumPoses(const std::string& path, const std::vector<StampedPose>& poses) {
  std::ostringstream os;
  os << std::setprecision(17) << "# timestamp tx ty tz qx qy qz qw\n";
  for (const StampedPose& p : poses) {
    const Eigen::Quaterniond q(p.T_world_sensor.rotation());
    const Eigen::Vector3d t = p.T_world_sensor.translation();
    os << p.stamp_s << " " << t.x() << " " << t.y() << " " << t.z() << " " << q.x() << " "
       << q.y() << " " << q.z() << " " << q.w() << "\n";
  }
  WriteFileAtomic(path, os.str());
}

PoseFileKind DetectPoseFileKind(const std::string& path, std::string* why) {
  std::string reason = "no line with values";
  PoseFileKind kind = PoseFileKind::kUnknown;
  ForEachDataLine(Slurp(path), [&](int line_no, const std::vector<std::string_view>& toks) {
    const std::string at = " values on line " + std::to_string(line_no);
    if (toks.size() == 12) {
      kind = PoseFileKind::kKitti;
      reason = "12" + at + " (KITTI)";
    } else if (toks.size() == 8) {
      kind = PoseFileKind::kTum;
      reason = "8" + at + " (TUM)";
    } else {
      reason = std::to_string(toks.size()) + at + ", neither KITTI (12) nor TUM (8)";
    }
    return false;
  });
  if (why) *why = reason;
  return kind;
}

// ---- 3DTK ----

Eigen::Vector3d UosPointToRoomex(const Eigen::Vector3d& p_uos_cm) {
  return 0.01 * (UosToRoomexAxes() * p_uos_cm);
}

Eigen::Isometry3d UosPoseToRoomex(const Eigen::Matrix4d& T_uos, const std::string& where) {
  const Eigen::Matrix3d P = UosToRoomexAxes();
  const Eigen::Matrix3d R = CheckRotation(T_uos.topLeftCorner<3, 3>(), where);
  return MakePose(P * R * P.transpose(), 0.01 * (P * T_uos.topRightCorner<3, 1>()));
}

Eigen::Matrix4d UosEulerToMatrix(const Eigen::Vector3d& t, const Eigen::Vector3d& theta) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(theta.x(), Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(theta.y(), Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(theta.z(), Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = t;
  return T;
}

Eigen::Isometry3d Read3dtkPose(const std::string& path) {
  std::vector<double> all;
  ForEachNumberLine(path, Slurp(path), [&](int, const std::vector<double>& v) {
    all.insert(all.end(), v.begin(), v.end());
  });
  if (all.size() != 6)
    Fail(path, std::to_string(all.size()) +
                   " values, expected 6 (x y z in cm, then θx θy θz in degrees)");
  const double kDegToRad = M_PI / 180.0;
  const Eigen::Matrix4d T = UosEulerToMatrix(
      {all[0], all[1], all[2]}, {all[3] * kDegToRad, all[4] * kDegToRad, all[5] * kDegToRad});
  return UosPoseToRoomex(T, path);
}

Eigen::Isometry3d Read3dtkFrames(const std::string& path) {
  std::vector<double> last;
  int last_line = 0;
  ForEachNumberLine(path, Slurp(path), [&](int line_no, const std::vector<double>& v) {
    if (v.size() != 16 && v.size() != 17)
      Fail(Where(path, line_no), std::to_string(v.size()) +
                                     " values, expected 17 (a column-major 4x4 matrix and a code)");
    last = v;
    last_line = line_no;
  });
  if (last.empty()) Fail(path, "no frame (an empty .frames file)");
  Eigen::Matrix4d T;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) T(r, c) = last[4 * c + r];
  const Eigen::RowVector4d bottom = T.row(3);
  if ((bottom - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6) {
    std::ostringstream os;
    os << "last matrix row is (" << bottom << "), not (0 0 0 1): not a rigid transform";
    Fail(Where(path, last_line), os.str());
  }
  return UosPoseToRoomex(T, Where(path, last_line));
}

UosScan Read3dtkScan(const std::string& path) {
  UosScan scan;
  scan.points_sensor.reset(new Cloud);
  ForEachDataLine(Slurp(path), [&](int line_no, const std::vector<std::string_view>& toks) {
    if (line_no == 1 && toks.size() == 3 && toks[1] == "x") return true;  // "W x H" resolution
    if (toks.size() < 3)
      Fail(Where(path, line_no), std::to_string(toks.size()) + " values, expected x y z (cm)");
    double p[3];
    for (int a = 0; a < 3; ++a)
      if (!ParseNumberToken(toks[a], &p[a]))
        Fail(Where(path, line_no), "value " + QuoteToken(toks[a]) + " is not a number");
    ++scan.points_in_file;
    const Eigen::Vector3f q = UosPointToRoomex({p[0], p[1], p[2]}).cast<float>();
    if (q.allFinite()) scan.points_sensor->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
    else ++scan.dropped_nonfinite;
    return true;
  });
  scan.points_sensor->width = static_cast<std::uint32_t>(scan.points_sensor->size());
  scan.points_sensor->height = 1;
  scan.points_sensor->is_dense = true;
  return scan;
}

std::string KittiPoseLine(const Eigen::Isometry3d& T) {
  std::ostringstream os;
  os << std::setprecision(17);
  const Eigen::Matrix<double, 3, 4> m = T.matrix().topRows<3>();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) os << (r || c ? " " : "") << m(r, c);
  return os.str();
}

}  // namespace roomex::io

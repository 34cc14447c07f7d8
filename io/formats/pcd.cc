#include "io/formats/pcd.h"

#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "io/formats/atomic_file.h"

namespace roomex::io {
namespace fs = std::filesystem;

namespace {

std::uint64_t RegularFileBytes(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw std::runtime_error(path + ": cannot open: no such file");
  if (!fs::is_regular_file(st)) throw std::runtime_error(path + ": not a regular file");
  const std::uint64_t bytes = fs::file_size(path, ec);
  if (ec) throw std::runtime_error(path + ": cannot read its size: " + ec.message());
  return bytes;
}

// Reads `bytes` bytes at `offset`; the file may not have shrunk since its size was taken.
std::string ReadBytes(std::ifstream& in, const std::string& path, std::uint64_t offset,
                      std::uint64_t bytes) {
  std::string out(static_cast<std::size_t>(bytes), '\0');
  in.seekg(static_cast<std::streamoff>(offset));
  if (bytes > 0 && !in.read(out.data(), static_cast<std::streamsize>(bytes)))
    throw std::runtime_error(path + ": read failed (did the file change while it was read?)");
  return out;
}

struct OpenPcd {
  std::ifstream in;
  PcdHeader header;
};

void Open(const std::string& path, OpenPcd* f) {
  const std::uint64_t bytes = RegularFileBytes(path);
  f->in.open(path, std::ios::binary);
  if (!f->in) throw std::runtime_error(path + ": cannot open");
  // Nothing is allocated from the header's numbers until ParsePcdHeader has checked them.
  const std::string head = ReadBytes(f->in, path, 0, std::min<std::uint64_t>(bytes, kPcdHeadBytes));
  f->header = ParsePcdHeader(head, bytes, path);
}

void AppendFloat(float v, std::string* out) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);  // shortest exact form
  out->append(buf, r.ptr);
}

void AppendRaw(const void* p, std::size_t n, std::string* out) {
  out->append(static_cast<const char*>(p), n);
}

}  // namespace

PcdHeader ReadPcdHeader(const std::string& path) {
  OpenPcd f;
  Open(path, &f);
  return f.header;
}

Eigen::Isometry3d ViewpointPose(const PcdHeader& h) {
  const double* v = h.viewpoint;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(v[3], v[4], v[5], v[6]).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return T;
}

PcdScan ReadPcd(const std::string& path) {
  OpenPcd f;
  Open(path, &f);
  const PcdHeader& h = f.header;
  const std::string body = ReadBytes(f.in, path, h.body_offset_bytes, h.body_bytes());
  PcdPoints decoded;
  DecodePcdBody(h, body, path, &decoded);
  PcdScan scan;
  scan.format = h.data;
  scan.has_viewpoint = h.has_viewpoint;
  scan.T_world_sensor = ViewpointPose(h);
  scan.points_in_file = h.points;
  scan.dropped_nonfinite = decoded.dropped_nonfinite;
  scan.points_sensor.reset(new Cloud);
  Cloud& cloud = *scan.points_sensor;
  const std::size_t n = decoded.xyz.size() / 3;
  cloud.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    cloud[i] = pcl::PointXYZ(decoded.xyz[3 * i], decoded.xyz[3 * i + 1], decoded.xyz[3 * i + 2]);
  cloud.width = static_cast<std::uint32_t>(n);
  cloud.height = 1;
  cloud.is_dense = true;
  const Eigen::Vector3d t = scan.T_world_sensor.translation();
  cloud.sensor_origin_ = Eigen::Vector4f(t.x(), t.y(), t.z(), 0.0f);
  cloud.sensor_orientation_ = Eigen::Quaternionf(scan.T_world_sensor.rotation().cast<float>());
  return scan;
}

void WritePcd(const std::string& path, const Cloud& cloud, const Eigen::Isometry3d& T_world_sensor,
              PcdDataFormat format) {
  const std::size_t n = cloud.size();
  if (n > std::numeric_limits<std::uint32_t>::max() / 16)  // LZF may grow 1/32
    throw std::runtime_error(path + ": " + std::to_string(n) + " points are too many for one PCD");
  const Eigen::Quaterniond q(T_world_sensor.rotation());
  const Eigen::Vector3d t = T_world_sensor.translation();
  std::ostringstream os;
  os << std::setprecision(17)
     << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\n"
        "TYPE F F F\nCOUNT 1 1 1\nWIDTH "
     << n << "\nHEIGHT 1\nVIEWPOINT " << t.x() << " " << t.y() << " " << t.z() << " " << q.w()
     << " " << q.x() << " " << q.y() << " " << q.z() << "\nPOINTS " << n << "\nDATA "
     << ToString(format) << "\n";
  std::string text = os.str();
  if (format == PcdDataFormat::kAscii) {
    for (const pcl::PointXYZ& p : cloud) {
      AppendFloat(p.x, &text);
      text += ' ';
      AppendFloat(p.y, &text);
      text += ' ';
      AppendFloat(p.z, &text);
      text += '\n';
    }
  } else if (format == PcdDataFormat::kBinary) {
    for (const pcl::PointXYZ& p : cloud) {
      const float v[3] = {p.x, p.y, p.z};
      AppendRaw(v, sizeof(v), &text);
    }
  } else {
    std::vector<float> soa(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      soa[i] = cloud[i].x;
      soa[n + i] = cloud[i].y;
      soa[2 * n + i] = cloud[i].z;
    }
    const std::vector<std::uint8_t> lzf =
        LzfCompress(reinterpret_cast<const std::uint8_t*>(soa.data()), soa.size() * sizeof(float));
    const std::uint32_t sizes[2] = {static_cast<std::uint32_t>(lzf.size()),
                                    static_cast<std::uint32_t>(soa.size() * sizeof(float))};
    AppendRaw(sizes, sizeof(sizes), &text);
    AppendRaw(lzf.data(), lzf.size(), &text);
  }
  WriteFileAtomic(path, text);
}

}  // namespace roomex::io

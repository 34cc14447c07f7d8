#include "pipeline/scan_store.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "stages/ring.h"

namespace roomex {

ScanStore::ScanStore(std::string spill_dir) : dir_(std::move(spill_dir)) {
  if (dir_.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw std::runtime_error(dir_ + ": cannot create the scan store: " + ec.message());
}

ScanStore::ScanStore(PointLoader load) : load_(std::move(load)) {
  if (!load_) throw std::invalid_argument("ScanStore: empty point loader");
}

std::string ScanStore::PathOf(int i) const {
  char name[32];
  std::snprintf(name, sizeof(name), "scan_%06d.xyz", i);
  return (std::filesystem::path(dir_) / name).string();
}

int ScanStore::Add(const Scan& scan) {
  const int i = size();
  const std::size_t n = scan.points_sensor ? scan.points_sensor->size() : 0;
  points_ += n;
  if (load_) {
    Scan meta = scan;
    meta.points_sensor = nullptr;
    meta_.push_back(meta);
    return i;
  }
  if (dir_.empty()) {
    meta_.push_back(scan);
    return i;
  }
  // Raw float x y z triples; the count is the file size / 12.
  std::ofstream out(PathOf(i), std::ios::binary | std::ios::trunc);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& p = scan.points_sensor->points[k];
    const float xyz[3] = {p.x, p.y, p.z};
    out.write(reinterpret_cast<const char*>(xyz), sizeof(xyz));
  }
  if (!out) throw std::runtime_error(PathOf(i) + ": cannot write the stored scan");
  Scan meta = scan;
  meta.points_sensor = nullptr;
  meta_.push_back(meta);
  return i;
}

Scan ScanStore::Get(int i) const {
  Scan s = meta_.at(i);
  if (load_) {
    s.points_sensor = load_(s);
    if (!s.points_sensor) throw std::runtime_error("scan " + std::to_string(s.id) + ": no points");
    return s;
  }
  if (dir_.empty()) return s;
  const std::string path = PathOf(i);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": stored scan missing");
  in.seekg(0, std::ios::end);
  const std::size_t bytes = static_cast<std::size_t>(in.tellg());
  in.seekg(0);
  auto cloud = std::make_shared<Cloud>();
  cloud->points.resize(bytes / 12);
  for (auto& p : cloud->points) {
    float xyz[3];
    in.read(reinterpret_cast<char*>(xyz), sizeof(xyz));
    p.x = xyz[0];
    p.y = xyz[1];
    p.z = xyz[2];
  }
  if (!in) throw std::runtime_error(path + ": stored scan truncated");
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());
  cloud->height = 1;
  s.points_sensor = cloud;
  return s;
}

std::vector<int> ScanStore::InsideRing(const Ring2& ring) const {
  std::vector<int> out;
  for (int i = 0; i < size(); ++i) {
    const Eigen::Vector3d o = meta_[i].T_world_sensor.translation();
    if (PointInRing(ring, o.head<2>())) out.push_back(i);
  }
  return out;
}

}  // namespace roomex

// TriangleMesh helpers and the format dispatch of World::LoadAny.
#include "sim/world.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace roomex::sim {

void TriangleMesh::Append(const TriangleMesh& other) {
  const auto offset = static_cast<std::uint32_t>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  triangles.reserve(triangles.size() + other.triangles.size());
  for (const auto& t : other.triangles) {
    triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  }
}

void TriangleMesh::AddBox(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                          double yaw_rad) {
  const auto base = static_cast<std::uint32_t>(vertices.size());
  const Eigen::Vector3d half = 0.5 * size;
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  // Corner i has local coordinates (bit 0: x, bit 1: y, bit 2: z; set bit = +half).
  for (int i = 0; i < 8; ++i) {
    const double lx = (i & 1) ? half.x() : -half.x();
    const double ly = (i & 2) ? half.y() : -half.y();
    const double lz = (i & 4) ? half.z() : -half.z();
    vertices.emplace_back(static_cast<float>(center.x() + c * lx - s * ly),
                          static_cast<float>(center.y() + s * lx + c * ly),
                          static_cast<float>(center.z() + lz));
  }
  // Two triangles per face, counter-clockwise seen from outside (normals point out).
  static constexpr std::uint32_t kFaces[12][3] = {
      {0, 2, 3}, {0, 3, 1},  // -z
      {4, 5, 7}, {4, 7, 6},  // +z
      {0, 1, 5}, {0, 5, 4},  // -y
      {2, 6, 7}, {2, 7, 3},  // +y
      {0, 4, 6}, {0, 6, 2},  // -x
      {1, 3, 7}, {1, 7, 5},  // +x
  };
  for (const auto& f : kFaces) triangles.push_back({base + f[0], base + f[1], base + f[2]});
}

Eigen::AlignedBox3d TriangleMesh::Bounds() const {
  Eigen::AlignedBox3d box;  // empty
  for (const auto& v : vertices) box.extend(v.cast<double>());
  return box;
}

void CheckWorldBudget(const std::string& path, const World& world) {
  if (world.mesh.triangles.size() > kMaxWorldTriangles)
    throw std::runtime_error(path + ": " + std::to_string(world.mesh.triangles.size()) +
                             " triangles, more than the " + std::to_string(kMaxWorldTriangles) +
                             " a world may have");
  for (const auto& vertex : world.mesh.vertices) {
    const Eigen::Vector3d v = vertex.template cast<double>();
    if (v.allFinite() && v.cwiseAbs().maxCoeff() <= kMaxWorldExtentM) continue;
    {
      std::ostringstream os;
      os << path << ": a vertex at (" << v.x() << ", " << v.y() << ", " << v.z()
         << ") m lies beyond the world extent of +-" << kMaxWorldExtentM
         << " m (a coordinate, size or thickness far too large?)";
      throw std::runtime_error(os.str());
    }
  }
  const Vec2 s = world.start.xy();
  if (!s.allFinite() || s.cwiseAbs().maxCoeff() > kMaxWorldExtentM) {
    std::ostringstream os;
    os << path << ": the start (" << s.x() << ", " << s.y() << ") lies beyond the world extent of +-"
       << kMaxWorldExtentM << " m";
    throw std::runtime_error(os.str());
  }
}

bool KeepOutMap::Blocked(const Vec2& p_world) const {
  if (blocked.empty()) return false;
  const Vec2 q = (p_world - origin_world) / resolution_m;
  if (!(q.x() >= 0.0 && q.y() >= 0.0 && q.x() < width && q.y() < height)) return true;
  const auto ix = static_cast<std::size_t>(q.x()), iy = static_cast<std::size_t>(q.y());
  return blocked[iy * static_cast<std::size_t>(width) + ix] != 0;
}

World World::LoadAny(const std::string& path, const FloorPlanOptions& png,
                     const MeshOptions& mesh, const OctoMapWorldOptions& octomap) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  auto checked = [&path](World w) {
    CheckWorldBudget(path, w);
    return w;
  };
  if (ext == ".yaml" || ext == ".yml") return checked(LoadYamlWorld(path));
  if (ext == ".png") return checked(LoadFloorPlanPng(path, png));
  if (ext == ".stl" || ext == ".obj") return checked(LoadMesh(path, mesh));
  if (ext == ".bt" || ext == ".ot") return checked(LoadOctoMapWorld(path, octomap));
  throw std::runtime_error(path + ": unknown world format '" + ext +
                           "' (expected .yaml, .yml, .png, .stl, .obj, .bt or .ot)");
}

}  // namespace roomex::sim

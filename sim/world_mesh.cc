// LoadMesh: a triangle mesh from a binary or ASCII STL or a Wavefront OBJ file.
// STL: binary when the file size is exactly 84 + 50 * n for the count n in its header
// (binary files may also start with "solid"), otherwise ASCII if it starts with "solid".
// OBJ: only `v` and `f` lines are used; faces with more than three vertices are
// fan-triangulated, indices may be negative (relative), and `i/t/n`, `i//n`, `i/t` forms
// are accepted. After the up-axis conversion and the scale, the mesh is shifted so that
// its lowest point is at z = 0.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/world.h"

namespace roomex::sim {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the mesh file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw std::runtime_error(path + ": error reading the mesh file");
  return ss.str();
}

bool ParseDouble(const std::string& token, double* value) {
  if (token.empty()) return false;
  char* end = nullptr;
  *value = std::strtod(token.c_str(), &end);
  return end == token.c_str() + token.size();
}

// Adds a vertex, failing on non-finite coordinates.
void AddVertex(const std::string& where, double x, double y, double z, TriangleMesh* mesh) {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
    throw std::runtime_error(where + ": non-finite vertex coordinate");
  }
  mesh->vertices.emplace_back(static_cast<float>(x), static_cast<float>(y),
                              static_cast<float>(z));
}

void AddTriangleOfLastThree(TriangleMesh* mesh) {
  const auto n = static_cast<std::uint32_t>(mesh->vertices.size());
  mesh->triangles.push_back({n - 3, n - 2, n - 1});
}

TriangleMesh ParseBinaryStl(const std::string& path, const std::string& data) {
  std::uint32_t n = 0;
  std::memcpy(&n, data.data() + 80, 4);  // STL is little-endian, as is every target here
  TriangleMesh mesh;
  mesh.vertices.reserve(3 * static_cast<std::size_t>(n));
  mesh.triangles.reserve(n);
  for (std::uint32_t t = 0; t < n; ++t) {
    const char* rec = data.data() + 84 + 50 * static_cast<std::size_t>(t);
    float v[9];
    std::memcpy(v, rec + 12, sizeof(v));  // skip the normal
    const std::string where = path + ": triangle " + std::to_string(t);
    for (int k = 0; k < 3; ++k) AddVertex(where, v[3 * k], v[3 * k + 1], v[3 * k + 2], &mesh);
    AddTriangleOfLastThree(&mesh);
  }
  return mesh;
}

TriangleMesh ParseAsciiStl(const std::string& path, const std::string& data) {
  TriangleMesh mesh;
  std::istringstream in(data);
  std::string line;
  int line_no = 0;
  int in_facet = -1;  // vertices seen in the current facet, -1 outside a facet
  bool ended = false;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string word;
    if (!(ls >> word)) continue;
    const std::string where = path + ": line " + std::to_string(line_no);
    if (word == "facet") {
      if (in_facet >= 0) throw std::runtime_error(where + ": 'facet' inside a facet");
      in_facet = 0;
    } else if (word == "vertex") {
      if (in_facet < 0) throw std::runtime_error(where + ": 'vertex' outside a facet");
      if (in_facet >= 3) throw std::runtime_error(where + ": facet has more than 3 vertices");
      std::string sx, sy, sz, extra;
      double x, y, z;
      if (!(ls >> sx >> sy >> sz) || (ls >> extra) || !ParseDouble(sx, &x) ||
          !ParseDouble(sy, &y) || !ParseDouble(sz, &z)) {
        throw std::runtime_error(where + ": expected 'vertex x y z'");
      }
      AddVertex(where, x, y, z, &mesh);
      ++in_facet;
    } else if (word == "endfacet") {
      if (in_facet != 3) {
        throw std::runtime_error(where + ": facet must have exactly 3 vertices");
      }
      AddTriangleOfLastThree(&mesh);
      in_facet = -1;
    } else if (word == "endsolid") {
      ended = true;
      break;
    } else if (word != "solid" && word != "outer" && word != "endloop") {
      throw std::runtime_error(where + ": unexpected '" + word + "' in ASCII STL");
    }
  }
  if (in_facet >= 0) throw std::runtime_error(path + ": ASCII STL ends inside a facet");
  if (!ended) throw std::runtime_error(path + ": ASCII STL has no 'endsolid' (truncated?)");
  return mesh;
}

TriangleMesh ParseStl(const std::string& path, const std::string& data) {
  if (data.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    if (84 + 50 * static_cast<std::uint64_t>(n) == data.size()) return ParseBinaryStl(path, data);
  }
  // Not a consistent binary file: ASCII if it starts with "solid" and its first 84 bytes
  // hold no NUL (a binary header's triangle count nearly always has a zero byte).
  const std::size_t first = data.find_first_not_of(" \t\r\n");
  const bool text_head = data.find('\0') >= std::min<std::size_t>(data.size(), 84);
  if (first != std::string::npos && data.compare(first, 5, "solid") == 0 && text_head) {
    return ParseAsciiStl(path, data);
  }
  if (data.size() < 84) {
    throw std::runtime_error(path + ": file too short for a binary STL (" +
                             std::to_string(data.size()) + " bytes, header needs 84)");
  }
  std::uint32_t n = 0;
  std::memcpy(&n, data.data() + 80, 4);
  const std::uint64_t expected = 84 + 50 * static_cast<std::uint64_t>(n);
  const std::uint64_t complete = (data.size() - 84) / 50;
  throw std::runtime_error(path + ": truncated or malformed binary STL: header says " +
                           std::to_string(n) + " triangles (" + std::to_string(expected) +
                           " bytes) but the file has " + std::to_string(data.size()) +
                           " bytes; triangle " + std::to_string(complete) +
                           " is the first incomplete one");
}

TriangleMesh ParseObj(const std::string& path, const std::string& data) {
  TriangleMesh mesh;
  std::istringstream in(data);
  std::string line;
  int line_no = 0;
  std::vector<std::uint32_t> face;
  while (std::getline(in, line)) {
    ++line_no;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    std::string word;
    if (!(ls >> word)) continue;
    const std::string where = path + ": line " + std::to_string(line_no);
    if (word == "v") {
      std::string s[3];
      double c[3];
      if (!(ls >> s[0] >> s[1] >> s[2]) || !ParseDouble(s[0], &c[0]) ||
          !ParseDouble(s[1], &c[1]) || !ParseDouble(s[2], &c[2])) {
        throw std::runtime_error(where + ": expected 'v x y z'");
      }
      AddVertex(where, c[0], c[1], c[2], &mesh);
    } else if (word == "f") {
      face.clear();
      std::string token;
      while (ls >> token) {
        const std::string index_text = token.substr(0, token.find('/'));
        char* end = nullptr;
        const long long i = std::strtoll(index_text.c_str(), &end, 10);
        if (index_text.empty() || end != index_text.c_str() + index_text.size()) {
          throw std::runtime_error(where + ": bad face index '" + token + "'");
        }
        const long long n = static_cast<long long>(mesh.vertices.size());
        const long long zero_based = i > 0 ? i - 1 : n + i;
        if (i == 0 || zero_based < 0 || zero_based >= n) {
          throw std::runtime_error(where + ": face index " + std::to_string(i) +
                                   " out of range (" + std::to_string(n) +
                                   " vertices so far)");
        }
        face.push_back(static_cast<std::uint32_t>(zero_based));
      }
      if (face.size() < 3) throw std::runtime_error(where + ": face has fewer than 3 vertices");
      for (std::size_t k = 1; k + 1 < face.size(); ++k) {
        mesh.triangles.push_back({face[0], face[k], face[k + 1]});
      }
    }
    // Other statements (vt, vn, g, o, s, usemtl, mtllib, l, ...) carry no geometry.
  }
  return mesh;
}

}  // namespace

World LoadMesh(const std::string& path, const MeshOptions& options) {
  if (!(options.scale > 0.0) || !std::isfinite(options.scale)) {
    throw std::runtime_error(path + ": mesh scale must be a positive finite number");
  }
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (ext != ".stl" && ext != ".obj") {
    throw std::runtime_error(path + ": unknown mesh format '" + ext + "' (expected .stl or .obj)");
  }
  const std::string data = ReadFile(path);
  World world;
  world.name = std::filesystem::path(path).stem().string();
  world.mesh = ext == ".stl" ? ParseStl(path, data) : ParseObj(path, data);
  if (world.mesh.triangles.empty()) throw std::runtime_error(path + ": mesh has no triangles");

  for (auto& v : world.mesh.vertices) {
    Eigen::Vector3d p = v.cast<double>();
    if (options.up == MeshOptions::UpAxis::kY) p = Eigen::Vector3d(p.x(), -p.z(), p.y());
    p *= options.scale;
    v = p.cast<float>();
    if (!v.allFinite()) {
      throw std::runtime_error(path + ": vertex coordinate overflows after scaling");
    }
  }
  const Eigen::AlignedBox3d raw = world.mesh.Bounds();
  const float dz = static_cast<float>(raw.min().z());
  for (auto& v : world.mesh.vertices) v.z() -= dz;
  const Eigen::AlignedBox3d bounds = world.mesh.Bounds();
  world.start.x_m = 0.5 * (bounds.min().x() + bounds.max().x());
  world.start.y_m = 0.5 * (bounds.min().y() + bounds.max().y());
  world.start.yaw_rad = 0.0;
  world.wall_height_m = bounds.max().z() - bounds.min().z();
  if (!(world.wall_height_m > 0.0)) {
    throw std::runtime_error(path + ": mesh is flat (zero height)");
  }
  return world;
}

}  // namespace roomex::sim

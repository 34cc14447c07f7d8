// Closed solids of a triangle mesh and the inside test (sim/solid_index.h).
//
// Solids are the connected components of the mesh, by shared vertex index first (each
// box of a YAML or PNG world, even where boxes touch at a corner) and, for triangles
// left in open components, by vertices welded by exact position (an STL soup); a
// component is closed when every edge is shared by exactly two of its triangles wound in
// opposite directions, and the sign of its signed volume says whether the winding is
// outward. Inside-ness uses one ray: a point lies inside a closed solid exactly when the
// first of that solid's faces hit by a ray from the point is seen from behind (Embree,
// with a filter that collects every hit). The ray is cast only when the point is inside
// some solid's bounding box, so the test costs little.
#include "sim/solid_index.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <unordered_map>
#include <utility>
#include <vector>

namespace roomex::sim {
namespace {

struct HitList {
  RTCIntersectContext context;  // first member: Embree passes a pointer to it back
  std::vector<std::pair<float, std::uint32_t>>* hits;
};

void CollectHit(const RTCFilterFunctionNArguments* args) {
  const auto* list = reinterpret_cast<const HitList*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    list->hits->emplace_back(RTCRayN_tfar(args->ray, args->N, i),
                             RTCHitN_primID(args->hit, args->N, i));
    args->valid[i] = 0;  // reject: traversal goes on and reports every hit
  }
}

struct VertexKey {
  std::uint32_t x, y, z;
  bool operator==(const VertexKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct VertexKeyHash {
  std::size_t operator()(const VertexKey& k) const {
    std::uint64_t h = k.x * 0x9E3779B97F4A7C15ull;
    h ^= (h >> 29) + k.y * 0xBF58476D1CE4E5B9ull;
    h ^= (h >> 31) + k.z * 0x94D049BB133111EBull;
    return static_cast<std::size_t>(h ^ (h >> 32));
  }
};

std::uint32_t FloatBits(float f) {
  if (f == 0.0f) f = 0.0f;  // -0 and +0 weld
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

std::uint32_t Find(std::vector<std::uint32_t>* parent, std::uint32_t i) {
  while ((*parent)[i] != i) {
    (*parent)[i] = (*parent)[(*parent)[i]];
    i = (*parent)[i];
  }
  return i;
}

// Splits the triangles `tris` into groups that share a vertex id (`ids` maps a vertex
// index to its id) and appends them as components: component[t] for each t of `tris`,
// one `closed` flag per new component, set when each of the group's edges is used by
// exactly two of its triangles, once in each direction.
void GroupTriangles(const TriangleMesh& mesh, const std::vector<std::uint32_t>& ids,
                    const std::vector<std::uint32_t>& tris, std::vector<std::uint32_t>* component,
                    std::vector<char>* closed) {
  std::vector<std::uint32_t> parent(tris.size());
  std::iota(parent.begin(), parent.end(), 0u);
  std::unordered_map<std::uint32_t, std::uint32_t> first_of_id;
  for (std::size_t k = 0; k < tris.size(); ++k)
    for (int j = 0; j < 3; ++j) {
      const auto [it, fresh] =
          first_of_id.emplace(ids[mesh.triangles[tris[k]][j]], static_cast<std::uint32_t>(k));
      if (!fresh) parent[Find(&parent, static_cast<std::uint32_t>(k))] = Find(&parent, it->second);
    }
  std::unordered_map<std::uint32_t, std::uint32_t> root_to_component;
  for (std::size_t k = 0; k < tris.size(); ++k) {
    const std::uint32_t r = Find(&parent, static_cast<std::uint32_t>(k));
    const auto [it, fresh] = root_to_component.emplace(r, static_cast<std::uint32_t>(closed->size()));
    if (fresh) closed->push_back(1);
    (*component)[tris[k]] = it->second;
  }
  auto edge_key = [](std::uint32_t a, std::uint32_t b) {
    return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
  };
  std::unordered_map<std::uint64_t, std::pair<int, int>> edges;  // uses, net direction
  for (std::uint32_t t : tris)
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t a = ids[mesh.triangles[t][j]], b = ids[mesh.triangles[t][(j + 1) % 3]];
      if (a == b) {
        (*closed)[(*component)[t]] = 0;  // a degenerate triangle
        continue;
      }
      auto& e = edges[edge_key(a, b)];
      e.first += 1;
      e.second += a < b ? 1 : -1;
    }
  for (std::uint32_t t : tris)
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t a = ids[mesh.triangles[t][j]], b = ids[mesh.triangles[t][(j + 1) % 3]];
      if (a == b) continue;
      const auto& e = edges[edge_key(a, b)];
      if (e.first != 2 || e.second != 0) (*closed)[(*component)[t]] = 0;
    }
}

}  // namespace

struct SolidIndex::Impl {
  explicit Impl(const TriangleMesh& mesh);
  ~Impl();
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  int Orientation(std::uint32_t tri) const { return solid_sign_[component_[tri]]; }
  bool Inside(const Eigen::Vector3f& p) const;

  std::vector<std::uint32_t> component_;  // per triangle
  std::vector<int> solid_sign_;           // per component: +1, -1 closed; 0 open
  std::vector<Eigen::AlignedBox3f> solid_box_;  // per component (closed ones only used)
  std::vector<Eigen::Vector3f> tri_normal_;     // unit winding normal per triangle
  // 2D grid over x-y of the closed components whose box overlaps each cell.
  Eigen::Vector2f grid_origin_ = Eigen::Vector2f::Zero();
  float grid_cell_m_ = 1.0f;
  int grid_w_ = 0, grid_h_ = 0;
  std::vector<std::vector<std::uint32_t>> grid_;
  float ray_length_m_ = 1.0f;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
};

SolidIndex::Impl::Impl(const TriangleMesh& mesh) {
  const std::size_t nt = mesh.triangles.size();
  // Components by shared vertex indices first (a world of boxes: each box, even where
  // boxes touch at a corner); the triangles left in open components are then welded by
  // exact vertex position (a triangle soup from STL) and grouped again.
  component_.assign(nt, 0);
  std::vector<char> closed;
  std::vector<std::uint32_t> identity(mesh.vertices.size());
  std::iota(identity.begin(), identity.end(), 0u);
  std::vector<std::uint32_t> all_tris(nt);
  std::iota(all_tris.begin(), all_tris.end(), 0u);
  GroupTriangles(mesh, identity, all_tris, &component_, &closed);
  std::vector<std::uint32_t> open;
  for (std::uint32_t t : all_tris)
    if (!closed[component_[t]]) open.push_back(t);
  if (!open.empty()) {
    std::unordered_map<VertexKey, std::uint32_t, VertexKeyHash> weld;
    std::vector<std::uint32_t> welded(mesh.vertices.size());
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const Eigen::Vector3f& v = mesh.vertices[i];
      const VertexKey key{FloatBits(v.x()), FloatBits(v.y()), FloatBits(v.z())};
      welded[i] = weld.emplace(key, static_cast<std::uint32_t>(weld.size())).first->second;
    }
    GroupTriangles(mesh, welded, open, &component_, &closed);
  }
  const std::size_t nc = closed.size();
  // Signed volumes, boxes, normals.
  std::vector<double> volume(nc, 0.0);
  solid_box_.assign(nc, Eigen::AlignedBox3f());
  tri_normal_.resize(nt);
  bool any_finite = false;
  for (std::size_t t = 0; t < nt; ++t) {
    const Eigen::Vector3d a = mesh.vertices[mesh.triangles[t][0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[mesh.triangles[t][1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[mesh.triangles[t][2]].cast<double>();
    const Eigen::Vector3d cr = (b - a).cross(c - a);
    const double n = cr.norm();
    tri_normal_[t] = n > 0 && std::isfinite(n) ? Eigen::Vector3f((cr / n).cast<float>())
                                                 : Eigen::Vector3f::Zero();
    const std::uint32_t comp = component_[t];
    volume[comp] += a.dot(b.cross(c)) / 6.0;
    for (const auto& v : {a, b, c}) {
      if (v.allFinite()) {
        solid_box_[comp].extend(v.cast<float>());
        any_finite = true;
      } else {
        closed[comp] = 0;
      }
    }
  }
  solid_sign_.assign(nc, 0);
  for (std::size_t c = 0; c < nc; ++c) {
    if (!closed[c] || solid_box_[c].isEmpty()) continue;
    const double box_volume = solid_box_[c].cast<double>().volume();
    // A closed but flat component (two triangles back to back) encloses nothing.
    if (!(std::abs(volume[c]) > 1e-9 * std::max(box_volume, 1e-9))) continue;
    solid_sign_[c] = volume[c] > 0 ? 1 : -1;
  }
  if (!any_finite) return;
  // 2D grid of closed solids' boxes, at most 512 x 512 cells.
  Eigen::AlignedBox3f all;
  for (std::size_t c = 0; c < nc; ++c)
    if (solid_sign_[c] != 0) all.extend(solid_box_[c]);
  if (all.isEmpty()) return;
  const Eigen::Vector3f ext = all.sizes();
  ray_length_m_ = 2.0f * ext.norm() + 1.0f;
  grid_cell_m_ = std::max({1.0f, ext.x() / 512.0f, ext.y() / 512.0f});
  grid_origin_ = all.min().head<2>();
  grid_w_ = static_cast<int>(ext.x() / grid_cell_m_) + 1;
  grid_h_ = static_cast<int>(ext.y() / grid_cell_m_) + 1;
  grid_.assign(static_cast<std::size_t>(grid_w_) * grid_h_, {});
  for (std::size_t c = 0; c < nc; ++c) {
    if (solid_sign_[c] == 0) continue;
    const Eigen::AlignedBox3f& b = solid_box_[c];
    const int x0 = std::clamp(static_cast<int>((b.min().x() - grid_origin_.x()) / grid_cell_m_), 0, grid_w_ - 1);
    const int x1 = std::clamp(static_cast<int>((b.max().x() - grid_origin_.x()) / grid_cell_m_), 0, grid_w_ - 1);
    const int y0 = std::clamp(static_cast<int>((b.min().y() - grid_origin_.y()) / grid_cell_m_), 0, grid_h_ - 1);
    const int y1 = std::clamp(static_cast<int>((b.max().y() - grid_origin_.y()) / grid_cell_m_), 0, grid_h_ - 1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        grid_[static_cast<std::size_t>(y) * grid_w_ + x].push_back(static_cast<std::uint32_t>(c));
  }
  // Embree scene of the whole mesh (rays may hit any triangle; only closed solids count).
  device_ = rtcNewDevice("threads=1");
  if (!device_) throw std::runtime_error("coverage: cannot create an Embree device");
  scene_ = rtcNewScene(device_);
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                        RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                        mesh.vertices.size()));
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    for (int j = 0; j < 3; ++j) {
      const float f = mesh.vertices[i][j];
      v[3 * i + j] = std::isfinite(f) ? f : 0.0f;  // triangles with such vertices are open
    }
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0,
                                                             RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                             nt));
  for (std::size_t t = 0; t < nt; ++t)
    for (int j = 0; j < 3; ++j) idx[3 * t + j] = mesh.triangles[t][j];
  rtcSetGeometryIntersectFilterFunction(geom, &CollectHit);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene_, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene_);
}

SolidIndex::Impl::~Impl() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

bool SolidIndex::Impl::Inside(const Eigen::Vector3f& p) const {
  if (grid_.empty() || !p.allFinite()) return false;
  const int gx = static_cast<int>(std::floor((p.x() - grid_origin_.x()) / grid_cell_m_));
  const int gy = static_cast<int>(std::floor((p.y() - grid_origin_.y()) / grid_cell_m_));
  if (gx < 0 || gy < 0 || gx >= grid_w_ || gy >= grid_h_) return false;
  std::vector<std::uint32_t> candidates;
  for (std::uint32_t c : grid_[static_cast<std::size_t>(gy) * grid_w_ + gx])
    if (solid_box_[c].contains(p)) candidates.push_back(c);
  if (candidates.empty()) return false;
  // A direction off the axes, so the ray does not run along the edges of boxes.
  const Eigen::Vector3f d = Eigen::Vector3f(0.5773f, 0.3311f, 0.7454f).normalized();
  std::vector<std::pair<float, std::uint32_t>> hits;
  HitList list;
  rtcInitIntersectContext(&list.context);
  list.hits = &hits;
  RTCRayHit rh;
  rh.ray.org_x = p.x();
  rh.ray.org_y = p.y();
  rh.ray.org_z = p.z();
  rh.ray.dir_x = d.x();
  rh.ray.dir_y = d.y();
  rh.ray.dir_z = d.z();
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = ray_length_m_;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0.0f;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &list.context, &rh);
  for (std::uint32_t c : candidates) {
    float best_t = std::numeric_limits<float>::infinity();
    std::uint32_t best_tri = 0;
    for (const auto& [t, tri] : hits)
      if (component_[tri] == c && t < best_t) {
        best_t = t;
        best_tri = tri;
      }
    if (!std::isfinite(best_t)) continue;  // the ray leaves the box without a face: outside
    const float facing = solid_sign_[c] * tri_normal_[best_tri].dot(d);
    if (facing > 0.0f) return true;  // the solid's first face is seen from behind
  }
  return false;
}

SolidIndex::SolidIndex(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>(mesh)) {}

SolidIndex::~SolidIndex() = default;

int SolidIndex::Orientation(std::uint32_t tri) const { return impl_->Orientation(tri); }

bool SolidIndex::Inside(const Eigen::Vector3f& p) const { return impl_->Inside(p); }

}  // namespace roomex::sim

#include "stages/voxel.h"

#include "stages/ring.h"

#include <octomap/OcTree.h>


#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <stdexcept>

namespace roomex {

const char* ToString(VoxelState s) {
  switch (s) {
    case VoxelState::kUnseen: return "unseen";
    case VoxelState::kEmpty: return "empty";
    case VoxelState::kOccupied: return "occupied";
  }
  return "?";
}

void VoxelOptions::Validate() const {
  if (!(voxel_size_m >= 0.01 && voxel_size_m <= 2.0))
    throw std::invalid_argument("voxel.voxel_size_m: must be in [0.01, 2] m");
  if (!(xy_margin_m >= 0.0 && xy_margin_m <= 10.0))
    throw std::invalid_argument("voxel.xy_margin_m: must be in [0, 10] m");
  if (!(ceiling_margin_m >= 0.0 && ceiling_margin_m <= 10.0))
    throw std::invalid_argument("voxel.ceiling_margin_m: must be in [0, 10] m");
  if (!(floor_snap_m >= 0.0 && floor_snap_m <= 0.5))
    throw std::invalid_argument("voxel.floor_snap_m: must be in [0, 0.5] m");
  if (!(prob_hit > 0.5 && prob_hit < 1.0))
    throw std::invalid_argument("voxel.prob_hit: must be in (0.5, 1)");
  if (!(prob_miss > 0.0 && prob_miss < 0.5))
    throw std::invalid_argument("voxel.prob_miss: must be in (0, 0.5)");
  RequireOption(max_voxels >= 1e3 && max_voxels <= 2e8, "voxel.max_voxels",
                "must be in [1e3, 2e8]");
}

struct VoxelModel::Impl {
  explicit Impl(double res) : tree(res) {}
  octomap::OcTree tree;
  octomap::OcTreeKey key_min;  // key of voxel (0, 0, 0)
  octomap::OcTreeKey key_max;  // key of voxel dims - 1
};

namespace {

// Clips the segment a->b to the box; false if it misses. t0/t1 are the kept fractions.
bool ClipSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                 const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double* t0,
                 double* t1) {
  *t0 = 0.0;
  *t1 = 1.0;
  const Eigen::Vector3d d = b - a;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (a[k] < lo[k] || a[k] > hi[k]) return false;
      continue;
    }
    double ta = (lo[k] - a[k]) / d[k];
    double tb = (hi[k] - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    *t0 = std::max(*t0, ta);
    *t1 = std::min(*t1, tb);
    if (*t0 > *t1) return false;
  }
  return true;
}

}  // namespace

double VoxelModel::VoxelsToSpan(const Eigen::AlignedBox3d& b, double voxel_size_m) {
  double n = 1;
  for (int i = 0; i < 3; ++i) n *= std::ceil((b.max()[i] - b.min()[i]) / voxel_size_m) + 1;
  return std::isfinite(n) ? n : std::numeric_limits<double>::infinity();
}

namespace {
void CheckVoxelBudget(const Eigen::AlignedBox3d& b, const VoxelOptions& o) {
  const double n = VoxelModel::VoxelsToSpan(b, o.voxel_size_m);
  if (!(n <= o.max_voxels))
    throw std::length_error("voxel model: a cuboid of " + std::to_string(b.sizes().x()) + " x " +
                            std::to_string(b.sizes().y()) + " x " + std::to_string(b.sizes().z()) +
                            " m at voxel.voxel_size_m = " + std::to_string(o.voxel_size_m) +
                            " needs " + std::to_string(n) + " voxels, more than voxel.max_voxels = " +
                            std::to_string(o.max_voxels));
}
}  // namespace

VoxelModel::VoxelModel(const VoxelOptions& options, const Eigen::AlignedBox3d& bounds_world,
                       Ring2 footprint, bool clip)
    : impl_(std::make_unique<Impl>(options.voxel_size_m)),
      options_(options),
      footprint_(std::move(footprint)),
      clip_(clip) {
  options_.Validate();
  if (bounds_world.isEmpty())
    throw std::invalid_argument("VoxelModel: empty cuboid");
  CheckVoxelBudget(bounds_world, options_);
  impl_->tree.setProbHit(options_.prob_hit);
  impl_->tree.setProbMiss(options_.prob_miss);
  Eigen::AlignedBox3d b = bounds_world;
  b.min().z() = std::max(b.min().z(), 0.0);
  if (!(b.max().z() > b.min().z())) b.max().z() = b.min().z() + options_.voxel_size_m;
  // Half-open: a bound on a voxel face does not add the voxel beyond it.
  const double in = 1e-9;
  if (!impl_->tree.coordToKeyChecked(b.min().x(), b.min().y(), b.min().z(), impl_->key_min) ||
      !impl_->tree.coordToKeyChecked(b.max().x() - in, b.max().y() - in, b.max().z() - in,
                                     impl_->key_max))
    throw std::invalid_argument("VoxelModel: cuboid outside OctoMap's key range");
  Resnapshot();
}

VoxelModel::~VoxelModel() = default;
VoxelModel::VoxelModel(VoxelModel&&) noexcept = default;
VoxelModel& VoxelModel::operator=(VoxelModel&&) noexcept = default;

Eigen::AlignedBox3d VoxelModel::bounds_world() const {
  const double r = options_.voxel_size_m;
  const octomap::point3d lo = impl_->tree.keyToCoord(impl_->key_min);
  const octomap::point3d hi = impl_->tree.keyToCoord(impl_->key_max);
  return Eigen::AlignedBox3d(Eigen::Vector3d(lo.x(), lo.y(), lo.z()).array() - r / 2,
                             Eigen::Vector3d(hi.x(), hi.y(), hi.z()).array() + r / 2);
}

Eigen::Vector3d VoxelModel::Center(const VoxelIndex& v) const {
  octomap::OcTreeKey k;
  for (int i = 0; i < 3; ++i) k[i] = static_cast<octomap::key_type>(impl_->key_min[i] + v[i]);
  const octomap::point3d c = impl_->tree.keyToCoord(k);
  return {c.x(), c.y(), c.z()};
}

bool VoxelModel::Locate(const Eigen::Vector3d& p, VoxelIndex* v) const {
  octomap::OcTreeKey k;
  if (!impl_->tree.coordToKeyChecked(p.x(), p.y(), p.z(), k)) return false;
  for (int i = 0; i < 3; ++i) (*v)[i] = static_cast<int>(k[i]) - impl_->key_min[i];
  return Inside(*v);
}

int VoxelModel::Layer(double z_world) const {
  const octomap::key_type k = impl_->tree.coordToKey(z_world);
  return static_cast<int>(k) - impl_->key_min[2];
}

void VoxelModel::Grow(const Eigen::AlignedBox3d& bounds_world) {
  CheckVoxelBudget(bounds_world.merged(this->bounds_world()), options_);
  Eigen::AlignedBox3d b = bounds_world;
  b.min().z() = std::max(b.min().z(), 0.0);
  octomap::OcTreeKey lo, hi;
  if (!impl_->tree.coordToKeyChecked(b.min().x(), b.min().y(), b.min().z(), lo) ||
      !impl_->tree.coordToKeyChecked(b.max().x() - 1e-9, b.max().y() - 1e-9,
                                     b.max().z() - 1e-9, hi))
    throw std::invalid_argument("VoxelModel::Grow: cuboid outside OctoMap's key range");
  bool changed = false;
  for (int i = 0; i < 3; ++i) {
    if (lo[i] < impl_->key_min[i]) impl_->key_min[i] = lo[i], changed = true;
    if (hi[i] > impl_->key_max[i]) impl_->key_max[i] = hi[i], changed = true;
  }
  if (changed) Resnapshot();
}

namespace {
// A voxel's state in the octree: unseen where no node holds it.
VoxelState StateAt(const octomap::OcTree& tree, const octomap::OcTreeKey& k) {
  const octomap::OcTreeNode* n = tree.search(k);
  if (n == nullptr) return VoxelState::kUnseen;
  return tree.isNodeOccupied(n) ? VoxelState::kOccupied : VoxelState::kEmpty;
}
}  // namespace

int VoxelModel::Integrate(const Scan& scan, double angular_step_rad) {
  if (!scan.points_sensor) return 0;
  octomap::OcTree& tree = impl_->tree;
  const Eigen::AlignedBox3d box = bounds_world();
  // Keep clipped points a hair inside the box so their keys stay in the cuboid.
  const Eigen::Vector3d eps = Eigen::Vector3d::Constant(1e-6);
  const Eigen::Vector3d lo = box.min() + eps, hi = box.max() - eps;
  const Eigen::Vector3d origin = scan.T_world_sensor.translation();
  const Eigen::Matrix3d R = scan.T_world_sensor.linear();

  // Discretised like OctoMap's insertPointCloud(..., discretize = true): each end voxel
  // is traced once, towards its centre; clipped rays end on the cuboid's face.
  octomap::KeySet occupied_keys, free_keys;
  std::vector<Eigen::Vector3d> clipped_ends;
  int used = 0;
  for (const auto& q : scan.points_sensor->points) {
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) continue;
    Eigen::Vector3d p = origin + R * Eigen::Vector3d(q.x, q.y, q.z);
    if (p.z() < 1e-4 && p.z() >= -options_.floor_snap_m) p.z() = 1e-4;
    bool end_inside = true;
    if (clip_) {
      double t0, t1;
      if (!ClipSegment(origin, p, lo, hi, &t0, &t1)) continue;
      if (t1 < 1.0) {
        end_inside = false;
        p = origin + t1 * (p - origin);
      }
    }
    octomap::OcTreeKey end;
    if (!tree.coordToKeyChecked(p.x(), p.y(), p.z(), end)) continue;
    ++used;
    if (end_inside) {
      occupied_keys.insert(end);
    } else {
      clipped_ends.push_back(p);
      free_keys.insert(end);
    }
  }
  // Rays: to each occupied end voxel's centre, and to each clipped end.
  octomap::KeyRay ray;
  const octomap::point3d o(origin.x(), origin.y(), origin.z());
  auto trace = [&](const octomap::point3d& e) {
    if (tree.computeRayKeys(o, e, ray)) free_keys.insert(ray.begin(), ray.end());
  };
  for (const octomap::OcTreeKey& k : occupied_keys) trace(tree.keyToCoord(k));
  for (const Eigen::Vector3d& p : clipped_ends) trace(octomap::point3d(p.x(), p.y(), p.z()));

  const Eigen::AlignedBox3d kept(lo, hi);
  for (const octomap::OcTreeKey& k : free_keys) {
    if (occupied_keys.count(k)) continue;
    if (clip_) {
      const octomap::point3d c = tree.keyToCoord(k);
      if (!kept.contains(Eigen::Vector3d(c.x(), c.y(), c.z()))) continue;
    }
    tree.updateNode(k, false, true);
  }
  for (const octomap::OcTreeKey& k : occupied_keys) tree.updateNode(k, true, true);
  // Inner nodes are brought up to date when the tree is read (octree()), not after each
  // scan: that walks the whole tree, which for a building's model made the export
  // quadratic in the scans. The snapshot reads leaves, which lazy updates keep exact.
  inner_stale_ = true;
  ++scans_integrated_;
  // Only the voxels this scan updated can have changed state (updates are lazy, so no
  // node is pruned; a pruned node expanded on the way gives its children its own value):
  // the snapshot is refreshed there, not over the whole cuboid, which for a building's
  // model costs a search per voxel of the building on every scan.
  auto refresh = [&](const octomap::OcTreeKey& k) {
    const VoxelIndex v(k[0] - impl_->key_min[0], k[1] - impl_->key_min[1],
                       k[2] - impl_->key_min[2]);
    if (!Inside(v)) return;
    state_[Linear(v)] = StateAt(tree, k);
  };
  for (const octomap::OcTreeKey& k : free_keys) refresh(k);
  for (const octomap::OcTreeKey& k : occupied_keys) refresh(k);
  if (angular_step_rad > 0.0) {
    for (const octomap::OcTreeKey& k : occupied_keys) {
      const VoxelIndex v(k[0] - impl_->key_min[0], k[1] - impl_->key_min[1],
                         k[2] - impl_->key_min[2]);
      if (!Inside(v) || State(v) != VoxelState::kOccupied) continue;
      const Eigen::Vector3d n = SurfaceNormal(v);
      if (n.isZero()) continue;
      const float s = static_cast<float>(SampleSpacingM(origin, Center(v), n, angular_step_rad));
      auto [it, added] = best_spacing_m_.emplace(KeyOf(v), s);
      if (!added) it->second = std::min(it->second, s);
    }
  }
  return used;
}

std::uint64_t VoxelModel::KeyOf(const VoxelIndex& v) const {
  std::uint64_t key = 0;
  for (int i = 0; i < 3; ++i)
    key = (key << 16) | static_cast<std::uint16_t>(impl_->key_min[i] + v[i]);
  return key;
}

Eigen::Vector3d VoxelModel::SurfaceNormal(const VoxelIndex& v) const {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const VoxelIndex u = v + VoxelIndex(dx, dy, dz);
        if ((dx || dy || dz) && Inside(u) && State(u) == VoxelState::kEmpty)
          n += Eigen::Vector3d(dx, dy, dz).normalized();
      }
  const double len = n.norm();
  return len > 1e-9 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

double VoxelModel::BestSpacingM(const VoxelIndex& v) const {
  const auto it = best_spacing_m_.find(KeyOf(v));
  return it == best_spacing_m_.end() ? std::numeric_limits<double>::infinity() : it->second;
}

double SampleSpacingM(const Eigen::Vector3d& origin, const Eigen::Vector3d& target,
                      const Eigen::Vector3d& normal, double angular_step_rad) {
  const Eigen::Vector3d d = target - origin;
  const double r = d.norm();
  if (r < 1e-9) return 0.0;
  const double cos_incidence = std::max(0.1, std::abs(d.dot(normal)) / r);
  return r * angular_step_rad / cos_incidence;
}

void VoxelModel::ClearCylinder(const Vec2& xy, double radius_m, double z_lo_m,
                               double z_hi_m) {
  octomap::OcTree& tree = impl_->tree;
  const double r = options_.voxel_size_m;
  const float free_log = tree.getClampingThresMinLog();
  for (double z = z_lo_m; z <= z_hi_m + 1e-9; z += r)
    for (double y = xy.y() - radius_m; y <= xy.y() + radius_m + 1e-9; y += r)
      for (double x = xy.x() - radius_m; x <= xy.x() + radius_m + 1e-9; x += r) {
        octomap::OcTreeKey k;
        if (!tree.coordToKeyChecked(x, y, std::max(z, 0.0), k)) continue;
        const octomap::point3d c = tree.keyToCoord(k);
        if (std::hypot(c.x() - xy.x(), c.y() - xy.y()) > radius_m) continue;
        if (c.z() < z_lo_m || c.z() > z_hi_m) continue;
        tree.setNodeValue(k, free_log, true);
        // The snapshot changes only here: no need to read the whole cuboid again.
        const VoxelIndex v(k[0] - impl_->key_min[0], k[1] - impl_->key_min[1],
                           k[2] - impl_->key_min[2]);
        if (Inside(v)) state_[Linear(v)] = VoxelState::kEmpty;
      }
  inner_stale_ = true;
}

void VoxelModel::Resnapshot() {
  const Eigen::Vector3i old_dims = dims_;
  for (int i = 0; i < 3; ++i) dims_[i] = impl_->key_max[i] - impl_->key_min[i] + 1;
  state_.assign(static_cast<std::size_t>(dims_.x()) * dims_.y() * dims_.z(),
                VoxelState::kUnseen);
  octomap::OcTree& tree = impl_->tree;
  octomap::OcTreeKey k;
  for (int z = 0; z < dims_.z(); ++z)
    for (int y = 0; y < dims_.y(); ++y)
      for (int x = 0; x < dims_.x(); ++x) {
        k[0] = static_cast<octomap::key_type>(impl_->key_min[0] + x);
        k[1] = static_cast<octomap::key_type>(impl_->key_min[1] + y);
        k[2] = static_cast<octomap::key_type>(impl_->key_min[2] + z);
        state_[Linear({x, y, z})] = StateAt(tree, k);
      }
  // The footprint's columns depend on the cuboid only, not on what was seen.
  if (dims_ == old_dims && !footprint_mask_.empty()) return;
  footprint_mask_.assign(static_cast<std::size_t>(dims_.x()) * dims_.y(), 1);
  if (footprint_.size() >= 3) {
    for (int y = 0; y < dims_.y(); ++y)
      for (int x = 0; x < dims_.x(); ++x) {
        const Eigen::Vector3d c = Center({x, y, 0});
        footprint_mask_[y * dims_.x() + x] = PointInRing(footprint_, c.head<2>()) ? 1 : 0;
      }
  }
}

VoxelModel::Counts VoxelModel::CountInFootprint() const {
  Counts c;
  for (int z = 0; z < dims_.z(); ++z)
    for (int y = 0; y < dims_.y(); ++y)
      for (int x = 0; x < dims_.x(); ++x) {
        if (!InFootprint(x, y)) continue;
        switch (State(x, y, z)) {
          case VoxelState::kUnseen: ++c.unseen; break;
          case VoxelState::kEmpty: ++c.empty; break;
          case VoxelState::kOccupied: ++c.occupied; break;
        }
      }
  return c;
}

std::size_t VoxelModel::MemoryBytes() const {
  return impl_->tree.memoryUsage() + state_.capacity() * sizeof(VoxelState) +
         footprint_mask_.capacity() +
         best_spacing_m_.size() * (sizeof(std::uint64_t) + sizeof(float) + 2 * sizeof(void*));
}

const octomap::OcTree& VoxelModel::octree() const {
  if (inner_stale_) {
    impl_->tree.updateInnerOccupancy();
    inner_stale_ = false;
  }
  return impl_->tree;
}

void VoxelModel::OctreeToMaxLikelihoodPruned() {
  octree();  // inner nodes up to date first
  impl_->tree.toMaxLikelihood();
  PruneOctree();
}

void VoxelModel::PruneOctree() {
  octree();  // inner nodes up to date: a collapsed block takes its leaves' value
  impl_->tree.prune();
}

std::size_t VoxelModel::octree_nodes() const { return impl_->tree.size(); }

}  // namespace roomex

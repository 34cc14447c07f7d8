// The voxel model of paper section 4: a cuboid of voxels, each unseen, empty or
// occupied, filled by tracing a ray from each scan's origin to each of its points.
// OctoMap holds the occupancy (integration is OctoMap's ray keys and log-odds update);
// planning reads a dense snapshot of the cuboid, refreshed after each integration,
// because the next-best-view stage walks millions of rays over it (see bench/).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "stages/types.h"

namespace octomap {
class OcTree;
}  // namespace octomap

namespace roomex {

enum class VoxelState : std::uint8_t { kUnseen = 0, kEmpty = 1, kOccupied = 2 };
const char* ToString(VoxelState s);

struct VoxelOptions {
  double voxel_size_m = 0.2;     // voxel edge (the paper's 0.008 m^3)
  double xy_margin_m = 0.4;      // the cuboid extends this far around the room's bbox
  double ceiling_margin_m = 0.3; // the cuboid extends this far above the wall height
  double floor_snap_m = 0.05;    // returns this far below z = 0 count as floor
  double prob_hit = 0.7;         // OctoMap occupancy update of a ray's end voxel
  double prob_miss = 0.4;        // OctoMap occupancy update of a voxel a ray crosses
  // The most voxels one model may span (the dense snapshot is a byte each, the octree
  // tens): 16 M voxels is a 16 x 16 x 2.8 m room at 0.05 m. A larger cuboid is refused.
  double max_voxels = 16e6;
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("voxel_size_m", voxel_size_m);
    v("xy_margin_m", xy_margin_m);
    v("ceiling_margin_m", ceiling_margin_m);
    v("floor_snap_m", floor_snap_m);
    v("prob_hit", prob_hit);
    v("prob_miss", prob_miss);
    v("max_voxels", max_voxels);
  }
  void Validate() const;         // throws std::invalid_argument naming the field
};

using VoxelIndex = Eigen::Vector3i;  // (ix, iy, iz) in the cuboid, 0-based

// A cuboid of voxels over `bounds_world` (rounded out to whole voxels, world-aligned
// like OctoMap's keys). Returns up to floor_snap_m below the floor (z = 0, range noise)
// are lifted into the lowest layer, so that no layer below the floor exists to be
// "unseen" for ever.
// `footprint` (world x-y, any orientation) marks the columns that count for planning;
// empty means every column. Rays are clipped to the cuboid when `clip` is true.
class VoxelModel {
 public:
  // Throws std::length_error naming voxel.max_voxels when the cuboid spans more voxels.
  VoxelModel(const VoxelOptions& options, const Eigen::AlignedBox3d& bounds_world,
             Ring2 footprint = {}, bool clip = true);
  ~VoxelModel();
  VoxelModel(VoxelModel&&) noexcept;
  VoxelModel& operator=(VoxelModel&&) noexcept;

  // Traces every finite point of `scan` (sensor frame, placed by T_world_sensor):
  // voxels crossed become more likely empty, end voxels more likely occupied. Returns
  // the number of points used (non-finite points and points outside are skipped).
  // With the sensor's angular step (> 0), each surface voxel the scan hit also records
  // the point spacing the scan gave it (SampleSpacingM), keeping the finest.
  int Integrate(const Scan& scan, double angular_step_rad = 0.0);
  // Marks the voxels whose centres lie in a vertical cylinder strongly empty: the
  // robot's body stood there, so that space is known free even where the scanner's
  // lowest beam cannot look (the blind cone under the scanner).
  void ClearCylinder(const Vec2& xy_world, double radius_m, double z_lo_m, double z_hi_m);
  // Voxels a cuboid over `bounds_world` would span at `voxel_size_m` (for budget checks).
  static double VoxelsToSpan(const Eigen::AlignedBox3d& bounds_world, double voxel_size_m);
  // Grows the cuboid to contain `bounds_world` (global3d); the footprint is kept. Throws
  // std::length_error, changing nothing, when that would exceed voxel.max_voxels.
  void Grow(const Eigen::AlignedBox3d& bounds_world);

  // The dense snapshot.
  const Eigen::Vector3i& dims() const { return dims_; }
  VoxelState State(const VoxelIndex& v) const { return state_[Linear(v)]; }
  VoxelState State(int x, int y, int z) const { return State(VoxelIndex(x, y, z)); }
  bool Inside(const VoxelIndex& v) const {
    return v.x() >= 0 && v.y() >= 0 && v.z() >= 0 && v.x() < dims_.x() &&
           v.y() < dims_.y() && v.z() < dims_.z();
  }
  bool InFootprint(int x, int y) const { return footprint_mask_[y * dims_.x() + x] != 0; }
  std::size_t Linear(const VoxelIndex& v) const {
    return (static_cast<std::size_t>(v.z()) * dims_.y() + v.y()) * dims_.x() + v.x();
  }
  Eigen::Vector3d Center(const VoxelIndex& v) const;  // world frame
  // The voxel containing `p_world`; false if outside the cuboid.
  bool Locate(const Eigen::Vector3d& p_world, VoxelIndex* v) const;
  // The layer containing height `z_world` (may be outside [0, dims.z)).
  int Layer(double z_world) const;
  double voxel_size_m() const { return options_.voxel_size_m; }
  const Ring2& footprint() const { return footprint_; }
  Eigen::AlignedBox3d bounds_world() const;

  struct Counts {
    int unseen = 0, empty = 0, occupied = 0;
  };
  Counts CountInFootprint() const;

  // The surface of an occupied voxel: the unit vector towards its empty 26-neighbours
  // (zero when it has none: nothing can see it).
  Eigen::Vector3d SurfaceNormal(const VoxelIndex& v) const;
  // The finest point spacing (m) a scan has given the surface in voxel v so far;
  // infinity if no scan recorded one.
  double BestSpacingM(const VoxelIndex& v) const;
  // Bytes held: the octree's own accounting plus the dense snapshot.
  std::size_t MemoryBytes() const;
  int scans_integrated() const { return scans_integrated_; }

  // The occupancy octree behind the model (OctoMap's OcTree, log-odds per voxel), for
  // exporters (io/formats/octomap_export.h); the type is only forward-declared here. Its
  // inner nodes are brought up to date here (scans update the leaves only).
  const octomap::OcTree& octree() const;
  // The same octree at OctoMap's maximum likelihood (each voxel at its clamping bound)
  // and pruned, in place, for an export that must not copy a building's tree. Only the
  // octree changes: the dense snapshot (State, and all planning) stays as it was.
  void OctreeToMaxLikelihoodPruned();
  // Collapses each block of 8 alike voxels of the octree into one node (OctoMap's
  // prune): every voxel keeps its value, and a later scan that updates one expands its
  // block again. For a model of a whole building built from many scans, so that its
  // settled free air and surfaces do not hold a node per voxel.
  void PruneOctree();
  std::size_t octree_nodes() const;  // nodes in the octree now (O(1))

 private:
  struct Impl;
  void Resnapshot();
  std::unique_ptr<Impl> impl_;
  VoxelOptions options_;
  Ring2 footprint_;
  bool clip_ = true;
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  std::vector<VoxelState> state_;
  std::vector<std::uint8_t> footprint_mask_;
  int scans_integrated_ = 0;
  // The octree's inner nodes lag its leaves (lazy updates) until octree() is called.
  mutable bool inner_stale_ = false;
  // Best spacing per surface voxel, by its OctoMap key (so that Grow keeps it).
  std::unordered_map<std::uint64_t, float> best_spacing_m_;
  std::uint64_t KeyOf(const VoxelIndex& v) const;
};

// The spacing of a scan's points on a surface at `target_world` with unit normal
// `normal` seen from `origin_world`, for a scanner whose beams are `angular_step_rad`
// apart: range * step / cos(incidence), the cosine held above 0.1 (grazing views).
double SampleSpacingM(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& target_world,
                      const Eigen::Vector3d& normal, double angular_step_rad);

}  // namespace roomex

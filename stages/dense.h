// The dense model: every scan in the world frame, voxel-filtered (one point per voxel,
// the centroid of the returns that fell into it). PCL's VoxelGrid is not used because
// its 32-bit voxel index overflows at 0.02 m over a building (2000^3 > 2^31 voxels);
// an open-addressing hash of 21-bit-per-axis voxel keys covers +-20 km at 0.02 m in
// about 34 bytes per voxel (std::unordered_map took 65).
#pragma once

#include <cstdint>
#include <vector>

#include "stages/types.h"

namespace roomex {

struct DenseOptions {
  double voxel_size_m = 0.02;  // voxel-filter edge of the dense cloud
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("voxel_size_m", voxel_size_m);
  }
  void Validate() const;       // throws std::invalid_argument naming the field
};

class DenseModel {
 public:
  explicit DenseModel(const DenseOptions& options = {});
  // Adds the finite points of `scan` (placed by T_world_sensor); returns how many.
  int Add(const Scan& scan);
  // The filtered cloud in the world frame (one centroid per voxel), in hash order
  // (the same for the same scans).
  Cloud::Ptr ToCloud() const;
  std::size_t size() const { return size_; }
  std::size_t MemoryBytes() const;
  const DenseOptions& options() const { return options_; }

 private:
  struct Slot {
    std::uint64_t key;  // voxel key + 1; 0 marks an empty slot
    float sum[3];
    std::uint32_t count;
  };
  Slot& Find(std::uint64_t key);
  void Grow();
  DenseOptions options_;
  std::vector<Slot> slots_;  // power-of-two size, linear probing, load <= 0.7
  std::size_t size_ = 0;
};

}  // namespace roomex

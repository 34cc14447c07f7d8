// Closed solids of a triangle mesh and a point-inside-solid test, used by surface
// sampling (sim/surface_samples.cc) to orient sample normals and to drop buried samples.
// Internal to roomex_sim: Embree stays in solid_index.cc.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>

#include "sim/world.h"

namespace roomex::sim {

class SolidIndex {
 public:
  // `mesh` must index only existing vertices. Throws std::runtime_error when Embree
  // cannot start.
  explicit SolidIndex(const TriangleMesh& mesh);
  ~SolidIndex();
  SolidIndex(const SolidIndex&) = delete;
  SolidIndex& operator=(const SolidIndex&) = delete;

  // +1 / -1: the triangle's winding normal points out of / into its closed solid;
  // 0: the triangle belongs to an open surface.
  int Orientation(std::uint32_t tri) const;
  // True if `p` lies inside some closed solid.
  bool Inside(const Eigen::Vector3f& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace roomex::sim

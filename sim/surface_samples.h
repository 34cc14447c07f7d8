// Samples of the true surfaces of a world's mesh, the reference against which coverage is
// scored (sim/coverage.h): area-weighted, seeded, with samples no sensor can see (faces
// buried in or flush against another closed solid) dropped.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sim/coverage_options.h"
#include "sim/world.h"

namespace roomex::sim {

// Samples of a mesh's surface, world frame. All vectors have one entry per sample.
struct SurfaceSamples {
  std::vector<Eigen::Vector3f> points;     // on the surface
  std::vector<Eigen::Vector3f> normals;    // unit normal of the sample's triangle (outward
                                           // for closed solids, else as the triangle winds)
  std::vector<std::uint32_t> triangles;    // index of the triangle each sample lies on
  // 1 when the sample lies on a closed solid (its normal points out of it; points behind
  // the face by more than behind_m do not cover it), 0 on an open, two-sided surface.
  // May be left empty (all two-sided) when samples are made by hand.
  std::vector<std::uint8_t> on_solid;
  double area_m2 = 0.0;                    // area of all (non-degenerate) triangles
  std::size_t buried_samples = 0;          // samples drawn, then dropped as buried
  double buried_area_m2 = 0.0;             // buried_samples / samples_per_m2
  std::size_t size() const { return points.size(); }
};

// Area-weighted samples: each triangle gets floor(A * density) samples plus one more with
// probability equal to the remainder, uniformly placed. Deterministic for a seed.
// Throws std::invalid_argument for bad options (or more than 1e8 samples) and
// std::runtime_error when a triangle indexes a missing vertex.
SurfaceSamples SampleSurfaces(const TriangleMesh& mesh, const CoverageOptions& options);

}  // namespace roomex::sim

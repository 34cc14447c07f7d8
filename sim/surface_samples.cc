// Surface sampling (sim/surface_samples.h).
//
// Buried samples. A sample is dropped when the point buried_probe_m in front of its face
// lies inside a closed solid of the mesh (its own or another): then the face is flush
// against, or inside, something solid (a wall's bottom on the floor slab, its top under
// the ceiling slab, the part of a wall's side inside the wall it meets, a box's bottom).
// The solids and the inside test are in sim/solid_index.h. Open surfaces (a lone floor
// quad) are two-sided: such a sample is buried only when both sides are inside solids.
// Faces coplanar with another solid's outer face (a wall's end flush with the outside of
// the wall it meets) are not buried and are sampled twice; they lie outside the building
// and no scan sees them.
#include "sim/surface_samples.h"

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>

#include "sim/solid_index.h"

namespace roomex::sim {
namespace {

constexpr double kMaxSamples = 1e8;

// Uniform in [0, 1) from the generator's raw bits: the same numbers on every standard
// library (std::uniform_real_distribution is implementation-defined).
double Uniform01(std::mt19937* rng) { return ((*rng)() >> 8) * (1.0 / 16777216.0); }

}  // namespace

SurfaceSamples SampleSurfaces(const TriangleMesh& mesh, const CoverageOptions& options) {
  options.Validate();
  const std::size_t nt = mesh.triangles.size();
  std::vector<double> area(nt, 0.0);
  SurfaceSamples out;
  for (std::size_t t = 0; t < nt; ++t) {
    for (int j = 0; j < 3; ++j)
      if (mesh.triangles[t][j] >= mesh.vertices.size())
        throw std::runtime_error("coverage: triangle " + std::to_string(t) + " indexes vertex " +
                                 std::to_string(mesh.triangles[t][j]) + " of a mesh with " +
                                 std::to_string(mesh.vertices.size()) + " vertices");
    const Eigen::Vector3d a = mesh.vertices[mesh.triangles[t][0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[mesh.triangles[t][1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[mesh.triangles[t][2]].cast<double>();
    const double A = 0.5 * (b - a).cross(c - a).norm();
    if (std::isfinite(A) && A > 1e-12) area[t] = A;
    out.area_m2 += area[t];
  }
  const double expected = out.area_m2 * options.samples_per_m2;
  if (expected > kMaxSamples)
    throw std::invalid_argument("coverage.samples_per_m2: " + std::to_string(options.samples_per_m2) +
                                " per m2 over " + std::to_string(out.area_m2) +
                                " m2 would give more than 1e8 samples");
  const auto reserve = static_cast<std::size_t>(expected * 1.01) + 16;
  out.points.reserve(reserve);
  out.normals.reserve(reserve);
  out.triangles.reserve(reserve);
  out.on_solid.reserve(reserve);
  std::unique_ptr<SolidIndex> solids;
  if (nt > 0) solids = std::make_unique<SolidIndex>(mesh);
  std::mt19937 rng(options.seed);
  const float probe = static_cast<float>(options.buried_probe_m);
  for (std::size_t t = 0; t < nt; ++t) {
    if (area[t] <= 0.0) continue;
    const double e = area[t] * options.samples_per_m2;
    auto n = static_cast<std::size_t>(std::floor(e));
    if (Uniform01(&rng) < e - std::floor(e)) ++n;
    const Eigen::Vector3d a = mesh.vertices[mesh.triangles[t][0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[mesh.triangles[t][1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[mesh.triangles[t][2]].cast<double>();
    Eigen::Vector3f normal = (b - a).cross(c - a).normalized().cast<float>();
    const int orientation = solids ? solids->Orientation(static_cast<std::uint32_t>(t)) : 0;
    if (orientation < 0) normal = -normal;
    for (std::size_t k = 0; k < n; ++k) {
      const double r1 = std::sqrt(Uniform01(&rng));
      const double r2 = Uniform01(&rng);
      const Eigen::Vector3f p = ((1.0 - r1) * a + r1 * (1.0 - r2) * b + r1 * r2 * c).cast<float>();
      if (solids && options.drop_buried) {
        const bool front = solids->Inside(p + probe * normal);
        const bool buried = orientation != 0 ? front : front && solids->Inside(p - probe * normal);
        if (buried) {
          ++out.buried_samples;
          continue;
        }
      }
      out.points.push_back(p);
      out.normals.push_back(normal);
      out.triangles.push_back(static_cast<std::uint32_t>(t));
      out.on_solid.push_back(orientation != 0 ? 1 : 0);
    }
  }
  out.buried_area_m2 = static_cast<double>(out.buried_samples) / options.samples_per_m2;
  return out;
}

}  // namespace roomex::sim

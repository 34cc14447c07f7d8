// Surface coverage: how much of the true world's surface a model (a point cloud in the
// world frame) has captured, and the same for an oracle that scans from every reachable
// position, i.e. the best any planner could do with this sensor and robot.
//
// The world's surfaces are sampled (area-weighted, seeded); a sample is covered at a
// tolerance t when some model point lies within t of it. `coverage` is the covered
// fraction at CoverageOptions::tolerance_m (default 0.04 m = 2 edges of the dense model's
// 0.02 m voxel); the curve repeats it at several tolerances, which separates "not dense
// enough" (covered at 0.2 m, missed at 0.02 m) from "never seen" (missed at every
// tolerance). Surfaces no position can see (the outside of the building, the floor
// under a wardrobe) stay uncovered in both numbers: compare coverage with the oracle's.
//
// This header declares the scorer and includes the rest of the coverage API:
//   sim/coverage_options.h  CoverageOptions (sampling, scoring and the oracle)
//   sim/surface_samples.h   SurfaceSamples, SampleSurfaces
//   sim/coverage_oracle.h   OracleOptions, OracleResult, ComputeOracle
//   sim/coverage_figure.h   CoverageFigureOptions, WriteCoverageFigure
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sim/coverage_figure.h"
#include "sim/coverage_options.h"
#include "sim/coverage_oracle.h"
#include "sim/robot.h"
#include "sim/surface_samples.h"
#include "sim/world.h"
#include "stages/sensor.h"
#include "stages/types.h"

namespace roomex::sim {

// Streaming scorer: AddPoints any number of times; memory is bounded by the samples (one
// float per sample, plus a hash of the samples into cells of the largest tolerance).
// The result does not depend on the order or the batching of the points.
class CoverageScorer {
 public:
  CoverageScorer(const SurfaceSamples& samples, const CoverageOptions& options);

  // Marks the samples within each tolerance of a point. Non-finite points are ignored.
  void AddPoints(const Cloud& points_world);
  void AddPoints(const std::vector<Eigen::Vector3f>& points_world);
  // Takes, per sample, the better of both: `other` must be a copy of this scorer (same
  // samples and options), e.g. one per thread. Throws std::invalid_argument otherwise.
  void MergeFrom(const CoverageScorer& other);

  double Coverage() const;  // fraction of samples covered at options.tolerance_m
  // At any tolerance in [MinToleranceM(), MaxToleranceM()] of the options; throws
  // std::invalid_argument outside it (finer distances are not tracked).
  double CoverageAt(double tolerance_m) const;
  // (tolerance_m, coverage) for each curve tolerance, ascending.
  std::vector<std::pair<double, double>> Curve() const;
  // Per sample, in SurfaceSamples order: 1 if covered at options.tolerance_m.
  std::vector<std::uint8_t> Covered() const;
  std::vector<std::uint8_t> CoveredAt(double tolerance_m) const;

  std::size_t num_samples() const;
  std::size_t points_added() const { return points_added_; }  // finite points seen
  const CoverageOptions& options() const { return options_; }

 private:
  struct Layout;
  template <typename PointAt>
  void AddPointsImpl(std::size_t count, const PointAt& point_at);
  float ToleranceSquared(double tolerance_m) const;

  CoverageOptions options_;
  std::shared_ptr<const Layout> layout_;  // shared by copies
  std::vector<float> best2_;              // per sample (bucket order): squared distance
  std::vector<float> bucket_worst2_;      // per bucket of samples: their largest best2_
  std::size_t points_added_ = 0;
};

// Coverage of the surfaces of one true room: the samples whose face looks into it (the
// sample moved 5 cm along its normal lies in the room's polygon, between the floor and
// the ceiling).
struct RoomCoverage {
  std::size_t room = 0;       // index into the rooms given
  std::string name;
  int samples = 0;            // samples of the room's surfaces
  double coverage = 0.0;      // covered fraction of them
  int seeable = -1;           // of them, what the oracle covers (-1 without an oracle)
  double of_oracle = -1.0;    // covered among those, over seeable (-1 without an oracle)
};
// One entry per room with at least one sample, worst first (by of_oracle when the oracle
// is given, else by coverage). `covered` (and `seeable`, when not empty) are per sample,
// in SurfaceSamples order. Throws std::invalid_argument on mismatched sizes.
std::vector<RoomCoverage> CoverageByRoom(const std::vector<TrueRoom>& rooms,
                                         const SurfaceSamples& samples,
                                         const std::vector<std::uint8_t>& covered,
                                         const std::vector<std::uint8_t>& seeable,
                                         double wall_height_m);

}  // namespace roomex::sim

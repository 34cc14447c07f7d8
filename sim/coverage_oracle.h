// The coverage oracle: scans from every reachable position of a lattice over the true
// world, scored like a model (sim/coverage.h), i.e. the best any planner could do with
// this sensor and robot.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "sim/coverage_options.h"
#include "sim/robot.h"
#include "sim/surface_samples.h"
#include "sim/world.h"
#include "stages/sensor.h"
#include "stages/types.h"

namespace roomex::sim {

struct OracleOptions {
  double grid_step_m = 1.0;  // spacing of the scan positions (a lattice through the start)
  int headings = 1;          // scans per position, yaw = start yaw + k * 360 / headings
  int threads = 0;           // worker threads, 0 = hardware concurrency (results do not
                             // depend on it)
  unsigned seed = 1;         // range noise: scan k is taken with seed + k
  // Throws std::invalid_argument naming the field.
  void Validate() const;
};

enum class OracleStatus {
  kOk,            // scanned from every reachable lattice position
  kStartBlocked,  // the start is not in the robot's free space: no positions, no scans
};
const char* ToString(OracleStatus s);

struct OracleResult {
  OracleStatus status = OracleStatus::kOk;
  std::vector<Vec2> positions_xy;  // world frame, lattice order (rows of increasing y)
  int scans = 0;                   // positions * headings
  std::size_t points = 0;          // points of all scans
  double coverage = 0.0;           // at CoverageOptions::tolerance_m
  std::vector<std::pair<double, double>> curve;  // as CoverageScorer::Curve()
  std::vector<std::uint8_t> covered;             // per sample, at tolerance_m
};

// Scans (the same Scanner and sensor as the exploration) from every position of a
// lattice of `grid_step_m` through world.start that the robot can reach from the start
// in the true world (its collision grid: obstacles between clearance and height,
// inflated by its radius). Where a lattice point itself is blocked, the reachable cell
// nearest to it within its lattice square stands in, so narrow spaces get a position.
// `progress` (optional) is called after each scan, from the worker threads one at a time.
OracleResult ComputeOracle(const World& world, const SensorOptions& sensor,
                           const RobotOptions& robot, const SurfaceSamples& samples,
                           const CoverageOptions& coverage, const OracleOptions& oracle,
                           const std::function<void(int done, int total)>& progress = {});

}  // namespace roomex::sim

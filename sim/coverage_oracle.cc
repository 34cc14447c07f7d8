// The coverage oracle (sim/coverage_oracle.h): one scan per heading from each reachable
// lattice position, scored by copies of one CoverageScorer on worker threads and merged.
#include "sim/coverage_oracle.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <exception>
#include <functional>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

#include "sim/coverage.h"
#include "sim/scanner.h"
#include "stages/grid.h"
#include "stages/plan.h"

namespace roomex::sim {

void OracleOptions::Validate() const {
  RequireOption(std::isfinite(grid_step_m) && grid_step_m >= 0.05 && grid_step_m <= 100.0,
                "oracle.grid_step_m", "must be in [0.05, 100]");
  RequireOption(headings >= 1 && headings <= 360, "oracle.headings", "must be in [1, 360]");
  RequireOption(threads >= 0 && threads <= 256, "oracle.threads", "must be in [0, 256]");
}

const char* ToString(OracleStatus s) {
  switch (s) {
    case OracleStatus::kOk: return "ok";
    case OracleStatus::kStartBlocked: return "start_blocked";
  }
  return "unknown";
}

namespace {

// Reachable lattice positions: through the start, step apart; a blocked lattice point is
// replaced by the reachable cell nearest to it within its (half-open) lattice square.
std::vector<Vec2> OraclePositions(const OccupancyGrid& grid, const DistanceField& field,
                                  const Vec2& start, double step) {
  std::vector<Vec2> out;
  const double res = grid.resolution_m();
  const Vec2 lo = grid.origin_world();
  const Vec2 hi = lo + res * Vec2(grid.width(), grid.height());
  const auto i0 = static_cast<long>(std::ceil((lo.x() - start.x()) / step - 0.5));
  const auto i1 = static_cast<long>(std::floor((hi.x() - start.x()) / step + 0.5));
  const auto j0 = static_cast<long>(std::ceil((lo.y() - start.y()) / step - 0.5));
  const auto j1 = static_cast<long>(std::floor((hi.y() - start.y()) / step + 0.5));
  for (long j = j0; j <= j1; ++j)
    for (long i = i0; i <= i1; ++i) {
      const Vec2 p = start + step * Vec2(static_cast<double>(i), static_cast<double>(j));
      if (std::isfinite(field.DistanceM(p))) {
        out.push_back(p);
        continue;
      }
      const Vec2 sq_lo = p - Vec2::Constant(0.5 * step), sq_hi = p + Vec2::Constant(0.5 * step);
      const CellIndex c0 = grid.ToCell(sq_lo), c1 = grid.ToCell(sq_hi);
      double best = std::numeric_limits<double>::infinity();
      Vec2 best_p = p;
      for (int cy = std::max(0, c0.iy); cy <= std::min(grid.height() - 1, c1.iy); ++cy)
        for (int cx = std::max(0, c0.ix); cx <= std::min(grid.width() - 1, c1.ix); ++cx) {
          const Vec2 w = grid.ToWorld({cx, cy});
          if (w.x() < sq_lo.x() || w.x() >= sq_hi.x() || w.y() < sq_lo.y() || w.y() >= sq_hi.y())
            continue;
          const double d = (w - p).squaredNorm();
          if (d < best && std::isfinite(field.DistanceM(w))) {
            best = d;
            best_p = w;
          }
        }
      if (std::isfinite(best)) out.push_back(best_p);
    }
  return out;
}

}  // namespace

OracleResult ComputeOracle(const World& world, const SensorOptions& sensor,
                           const RobotOptions& robot_options, const SurfaceSamples& samples,
                           const CoverageOptions& coverage, const OracleOptions& oracle,
                           const std::function<void(int done, int total)>& progress) {
  oracle.Validate();
  sensor.Validate();
  const CoverageScorer prototype(samples, coverage);
  OracleResult result;
  const Robot robot(world, robot_options);
  const OccupancyGrid& grid = robot.collision_grid();
  PlanOptions plan;
  plan.start_snap_m = 0.5;  // as the simulated robot plans its drives
  const DistanceField field(grid, world.start.xy(), plan);
  if (!field.start_ok()) {
    result.status = OracleStatus::kStartBlocked;
    result.covered = prototype.Covered();
    result.curve = prototype.Curve();
    return result;
  }
  result.positions_xy = OraclePositions(grid, field, world.start.xy(), oracle.grid_step_m);
  const int total = static_cast<int>(result.positions_xy.size()) * oracle.headings;
  result.scans = total;
  int threads = oracle.threads > 0 ? oracle.threads
                                   : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, std::min(threads, total));
  std::vector<CoverageScorer> scorers(static_cast<std::size_t>(threads), prototype);
  std::vector<std::size_t> points(static_cast<std::size_t>(threads), 0);
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::mutex mutex;
  int done = 0;
  std::exception_ptr error;
  auto work = [&](int w) {
    try {
      std::vector<Eigen::Vector3f> world_points;
      for (int k = next++; k < total && !failed; k = next++) {
        const Vec2& xy = result.positions_xy[static_cast<std::size_t>(k / oracle.headings)];
        Pose2 pose;
        pose.x_m = xy.x();
        pose.y_m = xy.y();
        pose.yaw_rad = world.start.yaw_rad + 2.0 * kPi * (k % oracle.headings) / oracle.headings;
        // One scanner per scan, seeded by the scan's index: the noise of a scan does not
        // depend on which thread takes it.
        Scanner scanner(world.mesh, sensor, oracle.seed + static_cast<unsigned>(k));
        const Scan scan = scanner.Take(SensorPoseAt(pose, sensor), k, 0.0);
        const Eigen::Matrix3f R = scan.T_world_sensor.rotation().cast<float>();
        const Eigen::Vector3f t = scan.T_world_sensor.translation().cast<float>();
        world_points.clear();
        for (const pcl::PointXYZ& q : scan.points_sensor->points)
          world_points.push_back(R * Eigen::Vector3f(q.x, q.y, q.z) + t);
        scorers[static_cast<std::size_t>(w)].AddPoints(world_points);
        points[static_cast<std::size_t>(w)] += world_points.size();
        if (progress) {
          std::lock_guard<std::mutex> lock(mutex);
          progress(++done, total);
        }
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!error) error = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < threads; ++w) pool.emplace_back(work, w);
  work(0);
  for (std::thread& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  CoverageScorer& merged = scorers[0];
  for (int w = 1; w < threads; ++w) merged.MergeFrom(scorers[static_cast<std::size_t>(w)]);
  for (std::size_t p : points) result.points += p;
  result.coverage = merged.Coverage();
  result.curve = merged.Curve();
  result.covered = merged.Covered();
  return result;
}

}  // namespace roomex::sim

#include "stages/nbv3d.h"

#include "stages/places.h"

#include <algorithm>
#include <functional>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

namespace roomex {

const char* ToString(Candidate3d::Status s) {
  switch (s) {
    case Candidate3d::Status::kOk: return "ok";
    case Candidate3d::Status::kCollision: return "collision";
    case Candidate3d::Status::kUnreachable: return "unreachable";
    case Candidate3d::Status::kVisited: return "visited";
  }
  return "?";
}

const char* ToString(Nbv3dOptions::Criterion c) {
  return c == Nbv3dOptions::Criterion::kSeen ? "seen" : "density";
}

const char* ToString(Nbv3dResult::Outcome o) {
  switch (o) {
    case Nbv3dResult::Outcome::kView: return "view";
    case Nbv3dResult::Outcome::kBelowVmin: return "below_v_min";
    case Nbv3dResult::Outcome::kNoCandidate: return "no_candidate";
    case Nbv3dResult::Outcome::kNoScannerLayer: return "no_scanner_layer";
  }
  return "?";
}

void Nbv3dOptions::Validate() const {
  if (!(target_spacing_m > 0.0 && target_spacing_m <= 1.0))
    throw std::invalid_argument("nbv3d.target_spacing_m: must be in (0, 1] m");
  if (min_visible_voxels < 0)
    throw std::invalid_argument("nbv3d.min_visible_voxels: must be >= 0");
  if (min_density_gain < 0)
    throw std::invalid_argument("nbv3d.min_density_gain: must be >= 0");
  if (!(candidate_step_m > 0.0 && candidate_step_m <= 5.0))
    throw std::invalid_argument("nbv3d.candidate_step_m: must be in (0, 5] m");
  if (!(max_view_range_m >= 0.0))
    throw std::invalid_argument("nbv3d.max_view_range_m: must be >= 0 (0 = sensor range)");
  if (headings < 1 || headings > 360)
    throw std::invalid_argument("nbv3d.headings: must be in [1, 360]");
  if (!(revisit_radius_m >= 0.0))
    throw std::invalid_argument("nbv3d.revisit_radius_m: must be >= 0");
  if (!(coarse_step_m >= 0.0 && coarse_step_m <= 5.0))
    throw std::invalid_argument("nbv3d.coarse_step_m: must be in [0, 5] m");
  if (threads < 1 || threads > 64)
    throw std::invalid_argument("nbv3d.threads: must be in [1, 64]");
}

namespace {
constexpr double kDeg = M_PI / 180.0;

double WrapPi(double a) {
  while (a > M_PI) a -= 2 * M_PI;
  while (a < -M_PI) a += 2 * M_PI;
  return a;
}
}  // namespace

Nbv3d::Nbv3d(const Nbv3dOptions& options, const SensorOptions& sensor,
             const BodyOptions& body)
    : options_(options), sensor_(sensor), body_(body) {
  options_.Validate();
  sensor_.Validate();
  body_.Validate();
  range_m_ = options_.max_view_range_m > 0.0
                 ? std::min(options_.max_view_range_m, sensor_.max_range_m)
                 : sensor_.max_range_m;
  angular_step_rad_ = sensor_.AngularStepRad();
}

bool Nbv3d::Gains(const VoxelModel& model, const Eigen::Vector3d& sensor_world, double yaw_rad,
                  const Target& t) const {
  if (t.normal.isZero()) return Visible(model, sensor_world, yaw_rad, t.voxel);
  // An undersampled surface: near enough for the spacing before any ray is walked.
  const double r = (t.centre_world - sensor_world).norm();
  if (r * angular_step_rad_ > options_.target_spacing_m) return false;
  return SampleSpacingM(sensor_world, t.centre_world, t.normal, angular_step_rad_) <=
             options_.target_spacing_m &&
         Visible(model, sensor_world, yaw_rad, t.voxel);
}

bool Nbv3d::InFieldOfView(const Eigen::Vector3d& d, double yaw_rad, double slack_rad) const {
  const double horizontal = std::hypot(d.x(), d.y());
  const double elevation = std::atan2(d.z(), horizontal);
  if (elevation < sensor_.elevation_min_deg * kDeg - slack_rad ||
      elevation > sensor_.elevation_max_deg * kDeg + slack_rad)
    return false;
  const double span_deg = sensor_.azimuth_max_deg - sensor_.azimuth_min_deg;
  if (span_deg >= 360.0 - 1e-9) return true;
  const double azimuth = WrapPi(std::atan2(d.y(), d.x()) - yaw_rad);
  return azimuth >= sensor_.azimuth_min_deg * kDeg - slack_rad &&
         azimuth <= sensor_.azimuth_max_deg * kDeg + slack_rad;
}

bool Nbv3d::Visible(const VoxelModel& model, const Eigen::Vector3d& origin, double yaw_rad,
                    const VoxelIndex& target) const {
  const Eigen::Vector3d end = model.Center(target);
  const Eigen::Vector3d d = end - origin;
  const double r = d.norm();
  if (r > range_m_ || r < sensor_.min_range_m) return false;
  const double res = model.voxel_size_m();
  // A voxel counts if any part of it could be in view: half a voxel of angular slack.
  if (!InFieldOfView(d, yaw_rad, std::atan2(0.5 * res, r))) return false;
  // Amanatides-Woo walk over the dense snapshot, from the sensor to the target's centre.
  const Eigen::Vector3d lo = model.bounds_world().min();
  Eigen::Vector3d u = (origin - lo) / res;
  VoxelIndex cur(static_cast<int>(std::floor(u.x())), static_cast<int>(std::floor(u.y())),
                 static_cast<int>(std::floor(u.z())));
  if (!model.Inside(cur)) return false;
  int step[3];
  double t_max[3], t_delta[3];
  for (int k = 0; k < 3; ++k) {
    const double dk = d[k] / res;
    if (std::abs(dk) < 1e-12) {
      step[k] = 0;
      t_max[k] = t_delta[k] = std::numeric_limits<double>::infinity();
    } else {
      step[k] = dk > 0 ? 1 : -1;
      const double boundary = dk > 0 ? std::floor(u[k]) + 1.0 : std::floor(u[k]);
      t_max[k] = (boundary - u[k]) / dk;
      t_delta[k] = 1.0 / std::abs(dk);
    }
  }
  const int max_steps = (target - cur).cwiseAbs().sum() + 3;
  for (int n = 0; n < max_steps; ++n) {
    if (cur == target) return true;
    if (n > 0 && model.State(cur) != VoxelState::kEmpty) return false;
    int k = 0;
    if (t_max[1] < t_max[k]) k = 1;
    if (t_max[2] < t_max[k]) k = 2;
    if (t_max[k] > 1.0) return cur == target;  // passed the end point
    cur[k] += step[k];
    t_max[k] += t_delta[k];
    if (!model.Inside(cur)) return false;
  }
  return cur == target;
}

std::vector<Nbv3d::Target> Nbv3d::Targets(const VoxelModel& model, Nbv3dResult* result) const {
  Nbv3dResult& out = *result;
  const Eigen::Vector3i& dims = model.dims();
  // Frontier: unseen voxels of the footprint next to an empty voxel.
  static const int kNeighbours[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0},
                                        {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int z = 0; z < dims.z(); ++z)
    for (int y = 0; y < dims.y(); ++y)
      for (int x = 0; x < dims.x(); ++x) {
        if (!model.InFootprint(x, y) || model.State(x, y, z) != VoxelState::kUnseen) continue;
        ++out.unseen;
        for (const auto& n : kNeighbours) {
          const VoxelIndex v(x + n[0], y + n[1], z + n[2]);
          if (model.Inside(v) && model.State(v) == VoxelState::kEmpty) {
            out.frontier_voxels.push_back({x, y, z});
            break;
          }
        }
      }
  out.frontier = static_cast<int>(out.frontier_voxels.size());
  std::vector<Target> targets;
  for (const VoxelIndex& v : out.frontier_voxels)
    targets.push_back({v, model.Center(v), Eigen::Vector3d::Zero()});
  if (options_.criterion == Nbv3dOptions::Criterion::kDensity) {
    for (int z = 0; z < dims.z(); ++z)
      for (int y = 0; y < dims.y(); ++y)
        for (int x = 0; x < dims.x(); ++x) {
          if (!model.InFootprint(x, y) || model.State(x, y, z) != VoxelState::kOccupied) continue;
          const VoxelIndex v(x, y, z);
          const Eigen::Vector3d n = model.SurfaceNormal(v);
          if (n.isZero()) continue;
          ++out.surface;
          if (model.BestSpacingM(v) <= options_.target_spacing_m) continue;
          out.undersampled_voxels.push_back(v);
          targets.push_back({v, model.Center(v), n});
        }
    out.undersampled = static_cast<int>(out.undersampled_voxels.size());
  }
  return targets;
}

void Nbv3d::Score(const VoxelModel& model, const std::vector<Target>& targets, int stride,
                  int headings, Nbv3dResult* result) const {
  Nbv3dResult& out = *result;
  const int n_targets = static_cast<int>(targets.size());
  // Score candidates against every target, in parallel over candidates: first those on
  // a lattice coarse_step_m apart, then every candidate within that step of the best
  // few of them (the gain changes little over a step: this finds the best at a fraction
  // of the cost); with coarse_step_m at or below candidate_step_m, every candidate.
  const int workers =
      std::max(1, std::min(options_.threads, static_cast<int>(out.candidates.size())));
  std::vector<std::vector<std::uint8_t>> seen(workers, std::vector<std::uint8_t>(n_targets, 0));
  auto score = [&](const std::vector<int>& which, int w) {
    std::vector<std::uint8_t> mine(n_targets);
    for (std::size_t k = w; k < which.size(); k += workers) {
      Candidate3d& c = out.candidates[which[k]];
      int best_count = -1;
      for (int h = 0; h < headings; ++h) {
        const double yaw = headings == 1 ? 0.0 : -M_PI + 2 * M_PI * h / headings;
        std::fill(mine.begin(), mine.end(), 0);
        int count = 0;
        for (int f = 0; f < n_targets; ++f)
          if (Gains(model, c.sensor_world, yaw, targets[f])) {
            mine[f] = 1;
            ++count;
          }
        if (count > best_count) {
          best_count = count;
          c.yaw_rad = yaw;
        }
        for (int f = 0; f < n_targets; ++f) seen[w][f] |= mine[f];
      }
      c.visible = std::max(0, best_count);
      c.scored = true;
    }
  };
  auto score_all = [&](const std::vector<int>& which) {
    std::vector<std::thread> pool;
    for (int w = 1; w < workers; ++w) pool.emplace_back(score, std::cref(which), w);
    score(which, 0);
    for (std::thread& t : pool) t.join();
  };
  auto better = [&](int a, int b) {  // a before b: more gain, then the shorter path
    const Candidate3d &ca = out.candidates[a], &cb = out.candidates[b];
    return ca.visible > cb.visible || (ca.visible == cb.visible && ca.path_m < cb.path_m);
  };
  const int coarse = static_cast<int>(std::lround(options_.coarse_step_m / model.voxel_size_m()));
  std::vector<int> first, then;
  for (int i = 0; i < static_cast<int>(out.candidates.size()); ++i) {
    const VoxelIndex& v = out.candidates[i].voxel;
    (coarse <= stride || (v.x() % coarse == 0 && v.y() % coarse == 0) ? first : then).push_back(i);
  }
  if (first.empty()) first.swap(then);
  score_all(first);
  if (!then.empty()) {
    std::sort(first.begin(), first.end(), better);
    first.resize(std::min<std::size_t>(first.size(), 3));
    std::vector<int> near;
    for (int i : then)
      for (int b : first)
        if ((out.candidates[i].voxel - out.candidates[b].voxel).head<2>().cwiseAbs().maxCoeff() <
            coarse) {
          near.push_back(i);
          break;
        }
    score_all(near);
  }
  for (int f = 0; f < n_targets; ++f) {
    bool any = false;
    for (int w = 0; w < workers; ++w) any |= seen[w][f] != 0;
    out.potential_seen += any;
  }

  for (std::size_t i = 0; i < out.candidates.size(); ++i) {
    if (!out.candidates[i].scored) continue;
    if (out.best < 0 || better(static_cast<int>(i), out.best)) out.best = static_cast<int>(i);
    ++out.scored;
  }
}

Nbv3dResult Nbv3d::Run(const VoxelModel& model, const DistanceField& distances,
                       const std::vector<Vec2>& visited) const {
  Nbv3dResult out;
  const Eigen::Vector3i& dims = model.dims();
  const std::vector<Target> targets = Targets(model, &out);
  // Candidates at scanner height.
  const int layer = model.Layer(sensor_.mount_height_m);
  if (layer < 0 || layer >= dims.z()) {
    out.room_done = true;
    out.outcome = Nbv3dResult::Outcome::kNoScannerLayer;
    return out;
  }
  const int stride =
      std::max(1, static_cast<int>(std::lround(options_.candidate_step_m / model.voxel_size_m())));
  const BodyCheck body(model, body_);
  const NearPlaces spent(visited, options_.revisit_radius_m);
  for (int y = 0; y < dims.y(); y += stride)
    for (int x = 0; x < dims.x(); x += stride) {
      if (!model.InFootprint(x, y) || model.State(x, y, layer) != VoxelState::kEmpty) continue;
      Candidate3d c;
      c.voxel = VoxelIndex(x, y, layer);
      const Eigen::Vector3d centre = model.Center(c.voxel);
      c.sensor_world = Eigen::Vector3d(centre.x(), centre.y(), sensor_.mount_height_m);
      const Vec2 xy = centre.head<2>();
      if (spent.Near(xy)) continue;
      if (!body.Free(xy)) {
        ++out.rejected_collision;
        continue;
      }
      c.path_m = distances.DistanceM(xy);
      if (!std::isfinite(c.path_m)) {
        ++out.rejected_unreachable;
        continue;
      }
      out.candidates.push_back(c);
    }
  out.potential_positions = static_cast<int>(out.candidates.size());

  const bool full_circle = sensor_.azimuth_max_deg - sensor_.azimuth_min_deg >= 360.0 - 1e-9;
  Score(model, targets, stride, full_circle ? 1 : options_.headings, &out);
  out.best_visible = out.best >= 0 ? out.candidates[out.best].visible : 0;
  if (out.best < 0) {
    out.room_done = true;
    out.outcome = Nbv3dResult::Outcome::kNoCandidate;
  } else if (out.best_visible < options_.VMin()) {
    out.room_done = true;
    out.outcome = Nbv3dResult::Outcome::kBelowVmin;
  } else {
    out.outcome = Nbv3dResult::Outcome::kView;
    const Candidate3d& b = out.candidates[out.best];
    for (const Target& t : targets)
      if (Gains(model, b.sensor_world, b.yaw_rad, t)) out.seen_by_best.push_back(t.voxel);
  }
  return out;
}

}  // namespace roomex

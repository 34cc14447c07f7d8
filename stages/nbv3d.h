// The next best view in 3D (paper section 4, after Blaer and Allen 2007).
// Candidates (PP) are empty voxels at scanner height inside the room's footprint whose
// body check passes (unseen = blocked) and that the 2D planner can reach. The score of a
// candidate is the number of frontier voxels it sees: unseen voxels of the footprint with
// an empty 6-neighbour, within the sensor's range and field of view, every voxel on the
// ray empty. The room is done when no candidate sees V_min of them.
// With the density criterion, a candidate also scores the undersampled surface voxels
// (occupied, no scan has yet sampled them as finely as target_spacing_m) that it would
// sample finely enough: seen at a range and incidence whose point spacing
// (SampleSpacingM) is at most target_spacing_m. V_min (min_density_gain) applies to the
// sum.
#pragma once

#include <vector>

#include "stages/plan.h"
#include "stages/reach.h"
#include "stages/sensor.h"
#include "stages/voxel.h"

namespace roomex {

struct Nbv3dOptions {
  enum class Criterion {
    kSeen,     // the paper's: a voxel is done once any ray has touched it
    kDensity,  // a surface voxel is done once a scan sampled it at target_spacing_m
  };
  Criterion criterion = Criterion::kDensity;
  double target_spacing_m = 0.09;   // density criterion: the point spacing that is enough
  int min_visible_voxels = 15;      // V_min (seen): below this the room is done
  int min_density_gain = 80;        // V_min (density): a gain in voxels of 0.04 m^2 each
  double candidate_step_m = 0.2;    // candidate spacing (a multiple of the voxel edge)
  // Candidates are scored on a lattice this far apart first, then around its best three
  // at candidate_step_m; at or below candidate_step_m (0), every candidate is scored.
  double coarse_step_m = 0.6;
  double max_view_range_m = 0.0;    // count voxels up to this range; 0 = sensor range
  int headings = 8;                 // headings tried when the sensor sees < 360 degrees
  double revisit_radius_m = 0.3;    // candidates this close to a scan position are spent
  int threads = 2;                  // worker threads for scoring
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("criterion", criterion);
    v("target_spacing_m", target_spacing_m);
    v("min_visible_voxels", min_visible_voxels);
    v("min_density_gain", min_density_gain);
    v("candidate_step_m", candidate_step_m);
    v("coarse_step_m", coarse_step_m);
    v("max_view_range_m", max_view_range_m);
    v("headings", headings);
    v("revisit_radius_m", revisit_radius_m);
    v("threads", threads);
  }
  void Validate() const;            // throws std::invalid_argument naming the field
  // The V_min of the criterion in use.
  int VMin() const { return criterion == Criterion::kDensity ? min_density_gain : min_visible_voxels; }
};
inline std::vector<EnumChoice<Nbv3dOptions::Criterion>> EnumChoices(Nbv3dOptions::Criterion) {
  return {{"seen", Nbv3dOptions::Criterion::kSeen}, {"density", Nbv3dOptions::Criterion::kDensity}};
}
const char* ToString(Nbv3dOptions::Criterion c);

struct Candidate3d {
  enum class Status { kOk, kCollision, kUnreachable, kVisited };
  Status status = Status::kOk;
  VoxelIndex voxel = VoxelIndex::Zero();
  Eigen::Vector3d sensor_world = Eigen::Vector3d::Zero();  // sensor origin
  double yaw_rad = 0.0;   // heading that sees most (sensors with < 360 degrees)
  double path_m = 0.0;    // 2D path length from the robot
  int visible = 0;        // gain: frontier voxels seen (+ undersampled ones sampled) from here
  bool scored = false;    // its gain was computed (see Nbv3dOptions::coarse_step_m)
};
const char* ToString(Candidate3d::Status s);

struct Nbv3dResult {
  // Why the 3D planner answered as it did: a view to take, or why the room is done.
  enum class Outcome {
    kView,            // the best candidate sees at least V_min voxels: go there
    kBelowVmin,       // the best candidate sees fewer than V_min (best_visible says how many)
    kNoCandidate,     // no candidate passed the checks (PP = 0)
    kNoScannerLayer,  // the room's box holds no layer at the scanner's height
  };
  Outcome outcome = Outcome::kNoCandidate;
  int best_visible = 0;         // the best candidate's gain (0 without one)
  int unseen = 0;               // U: unseen voxels of the footprint
  int frontier = 0;             // unseen voxels of the footprint with an empty neighbour
  int undersampled = 0;         // density criterion: surface voxels not sampled finely enough
  int surface = 0;              // density criterion: surface voxels of the footprint
  int potential_positions = 0;  // PP: candidates that passed every check
  int potential_seen = 0;       // PS: targets in the gain of at least one scored candidate
  int scored = 0;               // candidates whose gain was computed
  int rejected_collision = 0;   // candidates whose body touches occupied/unseen voxels
  int rejected_unreachable = 0; // candidates the 2D planner cannot reach
  std::vector<Candidate3d> candidates;  // the PP candidates, in voxel order
  int best = -1;                // index into candidates, -1 if none
  bool room_done = false;       // outcome != kView
  std::vector<VoxelIndex> frontier_voxels;
  std::vector<VoxelIndex> undersampled_voxels;
  std::vector<VoxelIndex> seen_by_best;  // the voxels the best candidate's gain counts
};

const char* ToString(Nbv3dResult::Outcome o);

class Nbv3d {
 public:
  Nbv3d(const Nbv3dOptions& options, const SensorOptions& sensor, const BodyOptions& body);
  // `distances` is the 2D planner's distance field from the robot over its map;
  // `visited` the scan positions so far (world x-y).
  Nbv3dResult Run(const VoxelModel& model, const DistanceField& distances,
                  const std::vector<Vec2>& visited) const;
  // Whether `target` is visible from `sensor_world` on the model: inside range and
  // field of view for heading `yaw_rad`, and every voxel strictly between is empty.
  bool Visible(const VoxelModel& model, const Eigen::Vector3d& sensor_world, double yaw_rad,
               const VoxelIndex& target) const;

 private:
  bool InFieldOfView(const Eigen::Vector3d& d_world, double yaw_rad, double slack_rad) const;
  // Whether a view from `sensor_world` at `yaw_rad` counts target t (frontier voxels
  // first, then undersampled ones) in its gain.
  struct Target {
    VoxelIndex voxel;
    Eigen::Vector3d centre_world;
    Eigen::Vector3d normal;  // zero for a frontier voxel
  };
  bool Gains(const VoxelModel& model, const Eigen::Vector3d& sensor_world, double yaw_rad,
             const Target& t) const;
  // The frontier voxels and, with the density criterion, the undersampled surface
  // voxels (filling their counts and lists in *out).
  std::vector<Target> Targets(const VoxelModel& model, Nbv3dResult* out) const;
  // Each candidate's gain (coarse lattice, then around its best), PS, and the best.
  void Score(const VoxelModel& model, const std::vector<Target>& targets, int stride,
             int headings, Nbv3dResult* out) const;
  Nbv3dOptions options_;
  SensorOptions sensor_;
  BodyOptions body_;
  double range_m_ = 0.0;
  double angular_step_rad_ = 0.0;
};

}  // namespace roomex

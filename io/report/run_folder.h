// The run folder: what one exploration leaves behind.
//   scans/scan_NNNNNN.pcd   one binary PCD per scan, VIEWPOINT = T_world_sensor
//   scans/poses.txt         KITTI: 12 numbers per line, row-major [R | t], one per scan
//   decisions.jsonl         one JSON object per decision
//   figures/                SVG pictures
//   report.json             the summary
#pragma once

#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "io/formats/atomic_file.h"
#include "io/formats/poses.h"
#include "pipeline/explorer.h"
#include "stages/rooms.h"

namespace roomex::io {

// Per-stage timing summary over all scans.
struct TimingSummary {
  double median_ms = 0.0;
  double p95_ms = 0.0;
  double max_ms = 0.0;
  int samples = 0;
};
std::map<std::string, TimingSummary> SummarizeTimes(const std::vector<StageTimes>& per_scan);
// The q-quantile of `v` (0.5: the median), interpolated between neighbours; 0 if empty.
double Quantile(std::vector<double> v, double q);

struct RunReport {
  std::string status;                 // "done" or "max_scans"
  std::string mode;
  std::string world;
  std::string sensor;
  int scans = 0;
  double path_length_m = 0.0;
  double explored_area_m2 = 0.0;
  double explored_outside_rooms_m2 = -1.0;  // rooms mode: explored area in no room at the end
  double reachable_free_area_m2 = 0.0;  // from the true world (simulation): by the robot
  double connected_free_area_m2 = 0.0;  // the same through gaps of any width
  int unreachable_goals = 0;
  int jump_edges_left = 0;            // open frontiers (jump edges > Δr) when it ended
  int frontiers_unreached = 0;        // of those, ones whose candidate was blocked or unreachable
  // Those frontiers, each with where its candidate stood and why it was not visited.
  struct FrontierLeft {
    Vec2 candidate_world = Vec2::Zero();
    std::string why;                  // "blocked: ...", "unreachable: ...", ...
  };
  std::vector<FrontierLeft> frontiers_left;
  std::vector<GivenUpGoal> goals_given_up;  // every goal given up, with why
  double wall_time_s = 0.0;
  std::vector<StageTimes> times_per_scan;
  std::vector<Room> rooms;            // detected rooms (rooms mode)
  std::vector<RoomProgress> room_progress;  // their 3D phases, one per room
  int scans_3d = 0;                   // scans taken on goals of the 3D planner
  // Memory: the process's peak resident set (getrusage), the same before the final
  // exports, and the largest voxel model held at any time.
  double peak_rss_mb = 0.0;
  double peak_rss_exploration_mb = 0.0;
  std::size_t voxel_model_peak_bytes = 0;
  std::size_t dense_points = 0;
  std::size_t dense_model_bytes = 0;
  // Each part's largest memory after any scan (Explorer::MemoryBytes), and how often the
  // dense model's tiles went to disk and came back.
  std::map<std::string, std::size_t> memory_peak_bytes;
  int dense_tiles_spilled = 0;
  int dense_tiles_appended = 0;
  int dense_tiles_compacted = 0;
  std::size_t dense_points_saturated = 0;  // returns dropped at a voxel's count limit
  // Simulation only (negative when not measured): surface coverage of the dense model
  // and of the oracle (scans from every reachable grid position), at tolerance_m, plus
  // the coverage at other tolerances.
  double coverage = -1.0;
  double coverage_oracle = -1.0;
  double coverage_tolerance_m = 0.0;
  int coverage_samples = 0;
  int oracle_positions = 0;
  std::vector<std::pair<double, double>> coverage_curve, coverage_oracle_curve;
  // Per true room of the world (when it names them), worst first: the coverage of the
  // surfaces facing into it, and of those the oracle covers (-1 without the oracle).
  struct RoomCoverage {
    std::string name;
    int samples = 0;
    double coverage = 0.0;
    double of_oracle = -1.0;
  };
  std::vector<RoomCoverage> coverage_by_room;
  // Simulation, when the world names its rooms: the detected rooms against them (room
  // means, as bench rooms scores them); detected_rooms -1: not scored.
  struct RoomScore {
    double precision_room_mean = 0.0;
    double recall_room_mean = 0.0;
    double mean_iou = 0.0;
    int detected_rooms = -1;
    int true_rooms = 0;
  };
  RoomScore room_score;
  std::map<std::string, std::string> files;  // what was exported, name -> relative path
  // Scans that did not enter the map, with the reason (a pose out of bounds, a failure in
  // the pipeline); returns beyond the sensor's range dropped from the scans that did.
  struct RefusedScan {
    int id = 0;
    std::string reason;
  };
  std::vector<RefusedScan> refused_scans;
  long long far_points_dropped = 0;
  // Poses: as each scan came (reported) and as it entered the map (after registration),
  // how registration went (scans by status), and the error of the poses against a
  // reference (the truth in simulation, a recording's reference poses), by name.
  std::vector<Eigen::Isometry3d> poses_reported, poses_used;
  std::map<std::string, int> registration_status;
  // Per scan fitted to a map: the median distance of its points to the map at the seed
  // and at the pose used (RegisterResult).
  std::vector<std::pair<double, double>> registration_distances_m;
  std::map<std::string, TrajectoryError> pose_errors;  // "used_vs_truth", ...
  std::string pose_reference;  // what the pose errors are measured against
  std::vector<std::string> write_errors;  // files that could not be written (disk full), why
};

// An exclusive claim on a run folder for as long as the object lives: an flock on
// <dir>/.roomex.lock, which also holds the claiming process's id. Two roomex processes
// never write into one run folder; the lock goes with the process (kill -9 included).
class RunFolderLock {
 public:
  // Creates `dir` when missing and locks it. Throws std::runtime_error naming the folder
  // (and the holder's pid) when another process holds it.
  explicit RunFolderLock(const std::string& dir);
  ~RunFolderLock();
  RunFolderLock(const RunFolderLock&) = delete;
  RunFolderLock& operator=(const RunFolderLock&) = delete;
  static constexpr const char* kFileName = ".roomex.lock";

 private:
  int fd_ = -1;
};

// What to do with a run folder that already holds files (the lock file aside).
enum class ExistingRunFolder {
  kRefuse,     // an error naming the folder ("use --force to overwrite it")
  kOverwrite,  // everything in it is removed first (--force)
  kKeep,       // used as it is (serve resuming from its journal)
};
// Locks `dir` (creating it), then applies `existing`. Throws std::runtime_error.
std::unique_ptr<RunFolderLock> ClaimRunFolder(const std::string& dir, ExistingRunFolder existing);

class RunFolder {
 public:
  // Creates `dir` with scans/ and figures/. When `latest_link` is non-empty, that path
  // becomes a symlink to `dir`.
  RunFolder(const std::string& dir, const std::string& latest_link);
  const std::string& dir() const { return dir_; }
  std::string FigurePath(const std::string& name) const;
  std::string ModelPath(const std::string& name) const;  // model/<name>, created on demand
  void WriteScan(const Scan& scan);
  // scans/scan_NNNNNN.pcd of a scan id (where WriteScan puts it).
  std::string ScanPath(int scan_id) const;
  // One line of decisions.jsonl: the robot's pose, the mode, every candidate with both
  // terms of eq. 3, the chosen goal (or done), and the reason.
  void AppendDecision(const Decision& d, const Pose2& robot, const std::string& outcome);
  void WriteReport(const RunReport& report) const;

 private:
  std::string dir_;
  std::ofstream poses_;
  std::ofstream decisions_;
};

}  // namespace roomex::io

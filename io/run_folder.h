// The run folder: what one exploration leaves behind.
//   scans/scan_NNNNNN.pcd   one binary PCD per scan, VIEWPOINT = T_world_sensor
//   scans/poses.txt         KITTI: 12 numbers per line, row-major [R | t], one per scan
//   decisions.jsonl         one JSON object per decision
//   figures/                SVG pictures
//   report.json             the summary
#pragma once

#include <fstream>
#include <map>
#include <string>
#include <vector>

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

struct RunReport {
  std::string status;                 // "done", "max_scans" or "stuck"
  std::string mode;
  std::string world;
  std::string sensor;
  int scans = 0;
  double path_length_m = 0.0;
  double explored_area_m2 = 0.0;
  double reachable_free_area_m2 = 0.0;  // from the true world (simulation)
  int unreachable_goals = 0;
  int jump_edges_left = 0;            // open frontiers (jump edges > Δr) when it ended
  int frontiers_unreached = 0;        // of those, ones whose candidate was blocked or unreachable
  double wall_time_s = 0.0;
  std::vector<StageTimes> times_per_scan;
  std::vector<Room> rooms;            // detected rooms (rooms mode)
};

class RunFolder {
 public:
  // Creates `dir` with scans/ and figures/. When `latest_link` is non-empty, that path
  // becomes a symlink to `dir`.
  RunFolder(const std::string& dir, const std::string& latest_link);
  const std::string& dir() const { return dir_; }
  std::string FigurePath(const std::string& name) const;
  void WriteScan(const Scan& scan);
  // One line of decisions.jsonl: the robot's pose, the mode, every candidate with both
  // terms of eq. 3, the chosen goal (or done), and the reason.
  void AppendDecision(const Decision& d, const Pose2& robot, const std::string& outcome);
  void WriteReport(const RunReport& report) const;

 private:
  std::string dir_;
  std::ofstream poses_;
  std::ofstream decisions_;
};

// Writes `text` to `path` through a temporary file and a rename, so a reader never sees
// half a file. Throws std::runtime_error naming the path.
void WriteFileAtomic(const std::string& path, const std::string& text);

// KITTI pose line (12 numbers, row-major 3x4).
std::string KittiPoseLine(const Eigen::Isometry3d& T);

}  // namespace roomex::io

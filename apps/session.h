// One exploration session: scans in, decisions out, everything written to a run folder.
// `explore` (simulation), `process` (a recorded sequence) and `serve` (a live driver)
// all drive the same Session, so they write the same run folder: scans and poses,
// decisions.jsonl, figures, the per-room voxel models, the dense model and report.json.
#pragma once

#include <chrono>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "io/formats/dense_tiles.h"
#include "io/report/run_folder.h"
#include "io/report/svg.h"
#include "pipeline/explorer.h"

namespace roomex::app {

struct SessionOptions {
  std::string out_dir;                 // the run folder
  // A folder that already holds files: refused (default), or emptied first (--force).
  io::ExistingRunFolder existing = io::ExistingRunFolder::kRefuse;
  bool claim_run_folder = true;        // lock it here (false: the caller holds the lock)
  std::string latest_link;             // symlink to it ("" = none)
  std::string name = "session";        // world or sequence name, in titles and the report
  bool figure_per_scan = true;         // figures/scan_NNN.svg and voxels_scan_NNN.svg
  bool export_models = true;           // model/room_<id>.ot, dense.ply|pcd, building.ot|bt
  bool write_scans = true;             // scans/scan_NNNNNN.pcd and poses.txt
  // figures/poses.svg, the scans placed by each set of poses: keeps a few points of every
  // scan (at most 100,000 in all). Set it when poses are registered or measured.
  bool pose_figure = false;
  // The pipeline's scan store keeps points in <out_dir>/store/ (removed at Finish) and
  // only poses in memory, so memory does not grow with every scan taken.
  bool scan_store_on_disk = true;
  double reachable_free_area_m2 = 0.0; // ground truth when known (simulation), else 0
  std::vector<Eigen::AlignedBox2d> context_boxes;  // grey background of the figures
};

class Session {
 public:
  Session(const PipelineOptions& options, const SessionOptions& session);
  ~Session();

  // Stores the scan in the run folder, runs the pipeline and logs the decision.
  // `robot` is where the robot stood for the scan.
  Decision Process(const Scan& scan, const Pose2& robot);
  // The robot could not reach the last goal: log it and replan.
  Decision GoalUnreachable(const Decision& failed, const Pose2& robot, const std::string& why);
  // Logs the outcome of the decision taken after the last scan (after any replanning)
  // and writes the figures of that scan. `path` is the robot's path so far (may be empty).
  void Settle(const Decision& d, const Pose2& robot, const std::string& outcome,
              const std::vector<Vec2>& path = {});
  // Ends the session with `status` ("done", "max_scans", ...): fills the report and
  // writes the exports. Then add what only the caller knows and call WriteReport().
  void Finish(const std::string& status, double path_length_m);
  // The poses each accepted scan should have had (the truth in simulation, a recording's
  // reference), in the order of the scans: Finish reports the error of the reported and
  // of the used poses against them ("<name>"), and draws them in figures/poses.svg.
  void SetReferencePoses(const std::string& name, std::vector<Eigen::Isometry3d> poses);
  void WriteReport() const;

  // After Finish: the pose errors and how registration went, each line starting "\n  "
  // ("" when the poses were neither registered nor measured).
  std::string PoseLines() const;
  // One progress line for the last settled decision.
  std::string ProgressLine(const Decision& d, int max_scans, double move_m,
                           int unreachable_now) const;

  const Explorer& explorer() const { return *explorer_; }
  io::RunReport& report() { return report_; }
  const io::RunFolder& folder() const { return *folder_; }
  const PipelineOptions& options() const { return explorer_->options(); }

 private:
  void SettleAndDraw(const Decision& d, const Pose2& robot, const std::string& outcome,
                     const std::vector<Vec2>& path);
  SessionOptions session_;
  std::unique_ptr<io::RunFolderLock> lock_;  // held for the whole session
  std::unique_ptr<io::RunFolder> folder_;
  std::unique_ptr<io::DenseTileFiles> dense_tiles_;  // outlives explorer_, which uses it
  std::unique_ptr<Explorer> explorer_;
  io::RunReport report_;
  std::vector<Vec2> scan_positions_;
  // A few points at scanner height of each accepted scan, in its sensor frame, for
  // figures/poses.svg: up to a quota per scan, halved (and the points kept thinned) each
  // time the total passes kPoseFigurePoints.
  std::vector<std::vector<Eigen::Vector3f>> band_points_sensor_;
  static constexpr std::size_t kPoseFigurePoints = 100000;
  std::size_t pose_figure_quota_ = 400, pose_figure_total_ = 0;
  std::string reference_name_;
  std::vector<Eigen::Isometry3d> reference_poses_;
  void WritePoseFigure();
  // figures/rooms.svg, and when it was last drawn (rooms mode).
  void WriteRoomsFigure();
  static constexpr std::chrono::seconds kRoomsFigureEvery{2};
  std::chrono::steady_clock::time_point rooms_figure_at_{};
  bool rooms_figure_stale_ = false;
};

// The process's peak resident set in MiB (VmHWM) since the last reset, and the reset.
double PeakRssMb();
void ResetPeakRss();

}  // namespace roomex::app

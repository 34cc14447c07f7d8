// `roomex process DIR`: a recorded scan sequence run through the same pipeline and the
// same Session as `roomex explore`, so it writes the same run folder. The robot did not
// drive to the goals: each scan's robot pose is the scan's own (x, y and yaw of
// T_world_sensor), and each decision is logged with the outcome "recorded".
//
// A scan that cannot be read (a malformed PCD, a bad 3DTK line) is reported on the error
// stream with its file and the reason, counted in report.json (`sequence.skipped_scans`)
// and skipped; the run goes on and every other scan is processed and exported. Such a
// run still writes everything, but its exit code is 1 (bad input), so that a script or
// CI notices. A sequence that cannot be read at all (no scans, a bad pose file, a bad
// PCD header when the poses are the VIEWPOINTs, which are all read before the first
// scan) stops before anything is written.
//
// Returns nearer to the sensor than the config's sensor.min_range_m are dropped (and
// counted): a simulated scan has none, a recorded one holds the robot's own body and
// near-field noise there, which would block the robot's own cell of the grid.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "io/report/run_folder.h"
#include "io/formats/sequence.h"
#include "pipeline/explorer.h"

namespace roomex::app {

// The floor as the lowest dense horizontal layer of a scan: a histogram of the world z of
// the points below the sensor; the lowest bin holding at least `min_fraction` of the
// fullest such bin (and `min_points`) starts the layer, its fullest bin within
// `layer_search_m` above is the layer's peak, and the floor is the median z of the points
// within one bin of that peak. A thick layer (a tilted or noisy scanner) puts floor returns
// into the obstacle band (slice.obstacle_min_m above z = 0); `process` warns about it.
struct FloorOptions {
  double bin_m = 0.05;             // m, histogram bin height
  double min_below_sensor_m = 0.2; // m, only points at least this far below the sensor
  double min_fraction = 0.2;       // a layer is dense with this fraction of the fullest bin
  int min_points = 30;             // and at least this many points
  double layer_search_m = 0.15;    // m, how far above the layer's first bin its peak may lie
  void Validate() const;           // throws std::invalid_argument naming the field
};

enum class FloorStatus { kOk, kNoPointsBelowSensor, kNoDenseLayer };
const char* ToString(FloorStatus s);

struct FloorEstimate {
  FloorStatus status = FloorStatus::kNoPointsBelowSensor;
  double floor_z_m = 0.0;  // m, world z of the floor (valid when kOk)
  double layer_low_m = 0.0;   // m, 5th percentile of z within two bins of the peak
  double layer_high_m = 0.0;  // m, 95th percentile (the layer's spread: tilt and noise)
  int layer_points = 0;    // points within one bin of the layer's peak
  int points_below = 0;    // points at least min_below_sensor_m below the sensor
};
// The floor under `scan` in its world frame (T_world_sensor applied to its points).
FloorEstimate EstimateFloorZ(const Scan& scan, const FloorOptions& options = {});

struct ProcessArgs {
  std::string dir;                      // the recorded sequence (or a run folder)
  std::string out_dir;                  // the run folder to write; must not be `dir`
  bool force = false;                  // overwrite a run folder that holds files
  std::string latest_link;              // symlink to the run folder ("" = none)
  std::string config_path;              // empty: code defaults
  std::optional<ExploreMode> mode;      // overrides the config
  std::optional<int> max_scans;         // process at most this many scans (all if unset)
  io::PoseSource pose_source = io::PoseSource::kAuto;  // where the poses come from
  std::string pose_file;                // KITTI/TUM file; empty: looked for beside the scans
  std::optional<double> floor_z_m;      // m, the floor's z in the recording: world shifted by -z
  bool floor_auto = false;              // estimate the floor from the first readable scan
  FloorOptions floor;                   // how it is estimated
  bool figure_per_scan = true;          // figures/scan_NNN.svg
  bool export_models = true;            // model/dense.ply|pcd, building.ot|bt, room_<id>.ot
  bool quiet = false;                   // no header, progress or summary lines
  // Register each scan against the scans before it (stages/register.h); poses that are
  // all the identity are taken as no odometry at all.
  bool register_scans = false;
  // Poses to measure the used ones against (another source of the same sequence, e.g.
  // 3dtk's registered .frames for a run on its odometry); unset: none.
  std::optional<io::PoseSource> reference_poses;
  std::string reference_pose_file;      // its KITTI/TUM file, for kitti or tum
};

struct SkippedScan {
  int index = 0;           // 0-based position in the sequence (-1: not a file, never in it)
  std::string path;        // the scan's file
  std::string error;       // the reader's message (names the file and the field)
};

struct ProcessOutcome {
  io::RunReport report;                // status "done", "sequence_end" or "max_scans"
  std::string run_dir;
  io::PoseSource pose_source = io::PoseSource::kAuto;  // the one chosen, never kAuto
  std::string pose_note;               // which pose source and why
  double world_z_offset_m = 0.0;       // m, added to every pose's z
  std::string floor_note;              // how the offset was chosen
  std::string register_note;           // how the scans were registered, or ""

  int scans_in_sequence = 0;
  std::uint64_t near_returns_dropped = 0;  // nearer than sensor.min_range_m to the sensor
  std::vector<SkippedScan> skipped;    // unreadable scans, in order
  // 0 when every scan was read, 1 when some were skipped (the run folder is complete).
  int ExitCode() const { return skipped.empty() ? 0 : 1; }
};

// Runs the sequence. Progress (the pose source, one line per scan, a summary) goes to
// `progress`, skipped scans to `errors`. Throws std::invalid_argument on misuse (bad
// options, OUT the same folder as DIR), std::runtime_error (io::FormatError,
// io::ConfigError) when the sequence or the config cannot be read.
ProcessOutcome ProcessSequence(const ProcessArgs& args, std::ostream& progress,
                               std::ostream& errors);

// `roomex process DIR [options]`: argv[1] == "process". Returns the exit code; throws
// UsageError (apps/flags.h, a std::invalid_argument) on misuse (exit 2 in Main) and
// std::runtime_error on bad input.
int Process(int argc, char** argv);

}  // namespace roomex::app

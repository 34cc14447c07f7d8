// `roomex explore`: a whole exploration in simulation, written to a run folder.
#pragma once

#include <iosfwd>
#include <optional>
#include <string>

#include "io/report/run_folder.h"
#include "pipeline/explorer.h"
#include "sim/coverage.h"
#include "sim/coverage_oracle.h"
#include "sim/robot.h"
#include "sim/world.h"

namespace roomex::app {

struct ExploreArgs {
  std::string world_path;              // YAML world, floor-plan PNG, STL or OBJ
  std::string config_path;             // empty: configs/default.yaml if found, else code defaults
  std::optional<ExploreMode> mode;     // overrides the config
  std::optional<int> max_scans;        // overrides the config
  std::optional<bool> rooms_in_3d;     // overrides the config
  std::optional<Nbv3dOptions::Criterion> criterion;  // overrides nbv3d.criterion
  std::string out_dir;                 // the run folder
  bool force = false;                  // overwrite a run folder that holds files
  std::string latest_link;             // symlink to the run folder ("" = none)
  unsigned seed = 1;                   // range noise
  bool figure_per_scan = true;         // figures/scan_NNN.svg
  bool quiet = false;                  // no progress lines
  sim::FloorPlanOptions floor_plan;    // how a PNG world is extruded
  bool score_coverage = true;          // sample the true surfaces, score the dense model
  bool oracle = true;                  // and the oracle (scans from every reachable spot)
  std::string oracle_cache_dir = "runs/.oracle";  // "" = recompute every time
  // Coverage tolerance: 2 voxel edges of the dense model (2 x dense.voxel_size_m, 0.04 m)
  // unless set; the curve adds finer and coarser tolerances.
  std::optional<double> coverage_tolerance_m;
  sim::CoverageOptions coverage;
  sim::OracleOptions oracle_options;
  bool export_models = true;           // model/dense.ply|pcd, building.ot|bt, room_<id>.ot
  // Odometry drift: the typical base's error (sim::OdometryOptions) times this; 0 = the
  // pipeline gets the true poses.
  double drift = 0.0;
  unsigned drift_seed = 1;
  // Scan registration on or off (default: the config's, and on whenever drift is on).
  std::optional<bool> register_scans;
  std::optional<RegisterOptions::Method> register_method;  // overrides register.method
};

struct ExploreOutcome {
  io::RunReport report;
  std::string run_dir;
  Pose2 world_start;  // where the world put the robot (true frame)
};

// Runs the loop scan -> decide -> drive until done or max_scans. Progress lines
// go to `progress`. Throws std::runtime_error (or io::ConfigError) on bad input.
ExploreOutcome RunSimulatedExploration(const ExploreArgs& args, std::ostream& progress);

// The oracle depends only on the world (its mesh, start and where the robot may not
// drive), the sensor, the robot and the scoring options: it is cached under a key of
// all of them.
std::string OracleKey(const sim::World& world, const SensorOptions& sensor,
                      const sim::RobotOptions& robot, const sim::CoverageOptions& c,
                      const sim::OracleOptions& o, unsigned seed);

// The command line: dispatches to the subcommands (each parses its flags with
// apps/flags.h); returns the exit code.
int Main(int argc, char** argv);

}  // namespace roomex::app

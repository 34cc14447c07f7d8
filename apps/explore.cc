#include "apps/explore.h"

#include <chrono>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "apps/bench_rooms.h"
#include "apps/bench_scale.h"
#include "apps/feed.h"
#include "apps/flags.h"
#include "apps/process.h"
#include "apps/serve.h"
#include "apps/session.h"
#include "apps/world.h"
#include "io/config/config.h"
#include "io/formats/model_export.h"
#include "io/formats/atomic_file.h"
#include "io/report/chart.h"
#include "io/report/svg.h"
#include "io/report/voxel_figure.h"
#include "sim/ground_truth.h"
#include "sim/odometry.h"
#include "sim/room_score.h"
#include "sim/robot.h"
#include "sim/scanner.h"
#include "sim/world.h"

namespace roomex::app {
namespace fs = std::filesystem;
namespace {

// Grey boxes of the true world at scanner height: occupied cells merged into row runs.
std::vector<Eigen::AlignedBox2d> ContextBoxes(const sim::World& world, double z_m) {
  GridOptions go;
  go.resolution_m = 0.05;
  go.robot_radius_m = 0.0;
  go.max_cells = 2e8;  // a raster of the true world, bounded by the world's own budget
  go.margin_m = 0.5;
  const OccupancyGrid g = sim::RasterizeBand(world.mesh, z_m - 0.05, z_m + 0.05, go);
  std::vector<Eigen::AlignedBox2d> out;
  for (int iy = 0; iy < g.height(); ++iy) {
    for (int ix = 0; ix < g.width();) {
      if (!g.Occupied({ix, iy})) {
        ++ix;
        continue;
      }
      int end = ix;
      while (end + 1 < g.width() && g.Occupied({end + 1, iy})) ++end;
      const Vec2 lo = g.ToWorld({ix, iy}) - Vec2::Constant(0.5 * go.resolution_m);
      const Vec2 hi = g.ToWorld({end, iy}) + Vec2::Constant(0.5 * go.resolution_m);
      out.emplace_back(lo, hi);
      ix = end + 1;
    }
  }
  return out;
}

std::string Timestamp() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y%m%d-%H%M%S", &tm);
  return buf;
}

bool LoadOracle(const std::string& file, std::size_t samples, sim::OracleResult* r) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  std::size_t n = 0, npos = 0, ncurve = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof(n));
  if (!in || n != samples) return false;
  r->covered.resize(n);
  in.read(reinterpret_cast<char*>(r->covered.data()), static_cast<std::streamsize>(n));
  in.read(reinterpret_cast<char*>(&r->coverage), sizeof(r->coverage));
  in.read(reinterpret_cast<char*>(&r->scans), sizeof(r->scans));
  in.read(reinterpret_cast<char*>(&npos), sizeof(npos));
  if (!in || npos > 1000000) return false;
  r->positions_xy.resize(npos);
  for (Vec2& p : r->positions_xy) in.read(reinterpret_cast<char*>(p.data()), 2 * sizeof(double));
  in.read(reinterpret_cast<char*>(&ncurve), sizeof(ncurve));
  if (!in || ncurve > 100) return false;
  r->curve.resize(ncurve);
  for (auto& c : r->curve) in.read(reinterpret_cast<char*>(&c), sizeof(c));
  return static_cast<bool>(in);
}

void SaveOracle(const std::string& file, const sim::OracleResult& r) {
  std::ostringstream out;
  const std::size_t n = r.covered.size(), npos = r.positions_xy.size(), ncurve = r.curve.size();
  out.write(reinterpret_cast<const char*>(&n), sizeof(n));
  out.write(reinterpret_cast<const char*>(r.covered.data()), static_cast<std::streamsize>(n));
  out.write(reinterpret_cast<const char*>(&r.coverage), sizeof(r.coverage));
  out.write(reinterpret_cast<const char*>(&r.scans), sizeof(r.scans));
  out.write(reinterpret_cast<const char*>(&npos), sizeof(npos));
  for (const Vec2& p : r.positions_xy) out.write(reinterpret_cast<const char*>(p.data()), 2 * sizeof(double));
  out.write(reinterpret_cast<const char*>(&ncurve), sizeof(ncurve));
  for (const auto& c : r.curve) out.write(reinterpret_cast<const char*>(&c), sizeof(c));
  std::error_code ec;
  fs::create_directories(fs::path(file).parent_path(), ec);
  io::WriteFileAtomic(file, out.str());
}
// The detected rooms scored against the world's true rooms as bench rooms scores them
// (sim/room_score.h), on a 0.1 m raster of the floor; not scored (detected_rooms -1) when
// the world names no rooms or lies outside [0, 2000] m.
io::RunReport::RoomScore ScoreRooms(const sim::World& world, const io::RunReport& report) {
  io::RunReport::RoomScore score;
  if (world.rooms.empty() || report.rooms.empty()) return score;
  constexpr double kRes = 0.1;
  Eigen::AlignedBox2d box;
  std::vector<Ring2> truth, detected;
  for (const sim::TrueRoom& r : world.rooms) {
    truth.push_back(r.polygon);
    for (const Vec2& v : r.polygon) box.extend(v);
  }
  for (const Room& r : report.rooms)
    if (r.merged_into < 0) detected.push_back(r.polygon);  // (merged: inside another's)
  if (box.min().minCoeff() < 0.0 || box.max().maxCoeff() > 2000.0) return score;
  const int w = static_cast<int>(std::ceil(box.max().x() / kRes)) + 1;
  const int h = static_cast<int>(std::ceil(box.max().y() / kRes)) + 1;
  const sim::LabelImage t = sim::RasterizeRooms(truth, w, h, kRes);
  const sim::LabelImage d = sim::RasterizeRooms(detected, w, h, kRes);
  std::vector<std::uint8_t> inside(t.labels.size());
  for (std::size_t i = 0; i < inside.size(); ++i) inside[i] = t.labels[i] > 0;
  const sim::SegmentationScore s = sim::Score(d, t, inside);
  score.precision_room_mean = s.precision_room_mean;
  score.recall_room_mean = s.recall_room_mean;
  score.mean_iou = s.mean_iou;
  score.detected_rooms = s.detected_rooms;
  score.true_rooms = s.gt_rooms;
  return score;
}

// Where the surface is missed, room by room (into the report and
// figures/coverage_rooms.svg), and the coverage at every tolerance
// (figures/coverage_curve.svg).
void WriteCoverageByRoom(const Session& session, const sim::World& world,
                         const sim::SurfaceSamples& samples,
                         const std::vector<std::uint8_t>& covered,
                         const std::vector<std::uint8_t>& seeable, ExploreMode mode,
                         io::RunReport* report) {
  const bool have_oracle = !seeable.empty();
  std::vector<io::ShadedRoom> shaded;
  for (const sim::RoomCoverage& c :
       sim::CoverageByRoom(world.rooms, samples, covered, seeable, world.wall_height_m)) {
    report->coverage_by_room.push_back({c.name, c.samples, c.coverage, c.of_oracle});
    shaded.push_back({c.name, world.rooms[c.room].polygon, have_oracle ? c.of_oracle : c.coverage});
  }
  char title[160];
  std::snprintf(title, sizeof(title), "surface covered at %.2f m, per room%s",
                report->coverage_tolerance_m, have_oracle ? ", of what the oracle covers" : "");
  if (!shaded.empty())
    io::WriteRoomShareSvg(session.folder().FigurePath("coverage_rooms.svg"), title, shaded);
  io::LineChart chart;
  chart.title = "coverage of the true surfaces against the tolerance";
  chart.x_label = "tolerance (m)";
  chart.y_label = "covered fraction";
  chart.log_x = true;
  chart.series.push_back({std::string(ToString(mode)), report->coverage_curve});
  if (have_oracle) chart.series.push_back({"oracle", report->coverage_oracle_curve, true});
  io::WriteFileAtomic(session.folder().FigurePath("coverage_curve.svg"), io::LineChartSvg(chart));
}

}  // namespace

std::string OracleKey(const sim::World& world, const SensorOptions& sensor,
                      const sim::RobotOptions& robot, const sim::CoverageOptions& c,
                      const sim::OracleOptions& o, unsigned seed) {
  std::ostringstream k;
  k << std::setprecision(17) << world.name << world.mesh.vertices.size() << ' '
    << world.mesh.triangles.size();
  std::size_t h = 0;
  for (const auto& v : world.mesh.vertices)
    h = h * 1000003u ^ std::hash<float>()(v.x() + 3 * v.y() + 7 * v.z());
  for (const auto& t : world.mesh.triangles) h = h * 1000003u ^ (t[0] + 31 * t[1] + 977 * t[2]);
  // Where the robot may not drive (an OctoMap world's space not known to be free) changes
  // where the oracle can scan from.
  const sim::KeepOutMap& ko = world.keep_out;
  k << ' ' << ko.origin_world.x() << ',' << ko.origin_world.y() << ',' << ko.resolution_m << ','
    << ko.width << ',' << ko.height << ','
    << std::hash<std::string>()(std::string(ko.blocked.begin(), ko.blocked.end()));
  k << ' ' << h << ' ' << world.start.x_m << ' ' << world.start.y_m << ' ' << sensor.name
    << static_cast<int>(sensor.model) << sensor.mount_height_m << sensor.min_range_m
    << sensor.max_range_m << sensor.range_noise_sigma_m << sensor.azimuth_min_deg
    << sensor.azimuth_max_deg << sensor.azimuth_step_deg << sensor.elevation_min_deg
    << sensor.elevation_max_deg << sensor.elevation_step_deg;
  for (double e : sensor.beam_elevations_deg) k << ',' << e;
  k << ' ' << robot.radius_m << robot.height_m << robot.clearance_m << robot.resolution_m << ' '
    << c.samples_per_m2 << c.tolerance_m << c.drop_buried << c.buried_probe_m << c.seed;
  for (double t : c.curve_tolerances_m) k << ',' << t;
  k << ' ' << o.grid_step_m << o.headings << o.seed << ' ' << seed;
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%016zx", std::hash<std::string>()(k.str()));
  return buf;
}


ExploreOutcome RunSimulatedExploration(const ExploreArgs& args, std::ostream& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  PipelineOptions options;
  const std::string config = Resolve(args.config_path);
  if (!config.empty()) options = io::LoadPipelineConfig(config);
  // An OctoMap world's drivable space and start are found for the robot of the config.
  sim::OctoMapWorldOptions octomap_world;
  octomap_world.robot_radius_m = options.grid.robot_radius_m;
  octomap_world.body_min_m = options.slice.obstacle_min_m;
  octomap_world.body_max_m = options.slice.obstacle_max_m;
  const sim::World world =
      sim::World::LoadAny(Resolve(args.world_path), args.floor_plan, {}, octomap_world);
  if (args.mode) options.explore.mode = *args.mode;
  if (args.max_scans) options.explore.max_scans = *args.max_scans;
  if (args.rooms_in_3d) options.explore.rooms_in_3d = *args.rooms_in_3d;
  if (args.criterion) options.nbv3d.criterion = *args.criterion;
  if (args.register_scans) options.registration.enabled = *args.register_scans;
  else if (args.drift > 0) options.registration.enabled = true;
  if (args.register_method) options.registration.method = *args.register_method;
  options.Validate();
  sim::OdometryOptions odometry_options = sim::OdometryOptions::None();
  if (args.drift > 0) {
    const sim::OdometryOptions typical;
    odometry_options.trans_sigma_m_per_sqrt_m = args.drift * typical.trans_sigma_m_per_sqrt_m;
    odometry_options.yaw_sigma_rad_per_sqrt_m = args.drift * typical.yaw_sigma_rad_per_sqrt_m;
    odometry_options.yaw_sigma_rad_per_sqrt_rad = args.drift * typical.yaw_sigma_rad_per_sqrt_rad;
    odometry_options.yaw_bias_rad_per_m = args.drift * typical.yaw_bias_rad_per_m;
    odometry_options.seed = args.drift_seed;
  }
  // Poses differ from the truth when the odometry drifts or registration moves them.
  const bool poses_estimated = odometry_options.Drifts() || options.registration.enabled;

  ExploreOutcome out;
  out.run_dir = args.out_dir;
  out.world_start = world.start;
  sim::Scanner scanner(world.mesh, options.sensor, args.seed);
  sim::RobotOptions robot_options;
  robot_options.radius_m = options.grid.robot_radius_m;
  robot_options.height_m = options.slice.obstacle_max_m;
  robot_options.clearance_m = options.slice.obstacle_min_m;
  sim::Robot robot(world, robot_options);
  const sim::GroundTruth truth = sim::ComputeGroundTruth(
      world, options.sensor.mount_height_m, options.slice.half_band_m, 0.02,
      &robot.collision_grid());
  // A world the robot cannot explore is an error that says why, not "done, 0% explored".
  if (!(truth.reachable_free_area_m2 > 0.0)) {
    std::ostringstream why;
    why << world.name << ": the start (" << world.start.x_m << ", " << world.start.y_m
        << ") has no free space around it at the scanner's height ("
        << options.sensor.mount_height_m
        << " m): it lies outside the building's walls, inside an obstacle, or the world has "
           "no walls that high";
    throw std::runtime_error(why.str());
  }
  SessionOptions so;
  so.out_dir = args.out_dir;
  so.existing = args.force ? io::ExistingRunFolder::kOverwrite : io::ExistingRunFolder::kRefuse;
  so.latest_link = args.latest_link;
  so.name = world.name;
  so.figure_per_scan = args.figure_per_scan;
  so.export_models = args.export_models;
  so.pose_figure = poses_estimated;
  so.reachable_free_area_m2 = truth.reachable_free_area_m2;
  so.context_boxes = ContextBoxes(world, options.sensor.mount_height_m);
  Session session(options, so);
  io::RunReport& report = session.report();
  report.connected_free_area_m2 = truth.connected_free_area_m2;
  std::string status = "max_scans";
  if (!args.quiet && !world.note.empty()) progress << "  world: " << world.note << "\n";
  if (!args.quiet)
    progress << "roomex explore: world " << world.name << " (" << world.mesh.triangles.size()
             << " triangles), sensor " << options.sensor.name << ", mode "
             << ToString(options.explore.mode) << ", reachable free area "
             << std::fixed << std::setprecision(1) << truth.reachable_free_area_m2
             << " m^2\n  run folder: " << args.out_dir << "\n";

  std::vector<Vec2> scan_positions;
  sim::Odometry odometry(odometry_options, robot.pose());
  std::vector<Eigen::Isometry3d> true_sensor_poses;  // of the scans the pipeline accepted
  double driven_at_last_scan_m = 0.0, turned_at_last_scan_rad = 0.0;  // the odometry's, then
  for (int i = 0; i < options.explore.ScanLimit(
                          session.explorer().exploration_polygon().AreaM2()); ++i) {
    const Pose2 pose = robot.pose();
    const Eigen::Isometry3d T_true = sim::SensorPoseAt(pose, options.sensor);
    // Taken at the true pose; the pipeline is told the odometry's.
    Scan scan = scanner.Take(T_true, i, static_cast<double>(i));
    scan.T_world_sensor = sim::SensorPoseAt(odometry.reported(), options.sensor);
    scan.odometry_driven_m = odometry.driven_m() - driven_at_last_scan_m;
    scan.odometry_turned_rad = odometry.turned_rad() - turned_at_last_scan_rad;
    scan_positions.push_back(pose.xy());
    Decision d = session.Process(scan, pose);
    if (!d.scan_refused) {
      true_sensor_poses.push_back(T_true);
      // The motion is counted from the last scan the pipeline took (a refused one never
      // reached the registration).
      driven_at_last_scan_m = odometry.driven_m();
      turned_at_last_scan_rad = odometry.turned_rad();
    }
    // Goals are in the map's frame. The robot drives to where the goal lies relative to
    // the pose the scan entered the map with, from where it truly stands.
    const Eigen::Isometry3d T_used =
        d.registration.status != RegisterResult::Status::kDisabled ? d.registration.T_world_sensor
                                                                   : scan.T_world_sensor;
    const Eigen::Isometry3d T_true_map = T_true * T_used.inverse();
    const double yaw_true_map = RobotPoseOf(T_true_map).yaw_rad;
    auto to_true = [&](const Vec2& goal_map) -> Vec2 {
      if (!poses_estimated) return goal_map;
      return (T_true_map * Eigen::Vector3d(goal_map.x(), goal_map.y(), T_used.translation().z()))
          .head<2>();
    };
    if (i == 0 && session.explorer().grid().width() == 0)
      throw std::runtime_error(world.name + ": the first scan, from the start (" +
                               std::to_string(pose.x_m) + ", " + std::to_string(pose.y_m) +
                               "), has no returns at the scanner's height: nothing to explore "
                               "(is the start outside the world, or are its walls lower than "
                               "the sensor?)");
    int unreachable_now = 0;
    sim::Robot::MoveResult move;
    while (d.kind == Decision::Kind::kGoal) {
      move = robot.DriveTo(to_true(d.goal.xy()));
      if (move.status == sim::Robot::MoveStatus::kArrived) {
        if (d.planner == Decision::Planner::k3d)
          robot.TurnTo(d.goal.yaw_rad + (poses_estimated ? yaw_true_map : 0.0));
        odometry.Follow(pose, move.path_world, robot.pose());
        break;
      }
      ++unreachable_now;
      d = session.GoalUnreachable(d, pose, ToString(move.plan_status));
    }
    const bool done = d.kind == Decision::Kind::kExplorationDone;
    session.Settle(d, pose, done ? "done" : "arrived", robot.trajectory());
    if (!args.quiet)
      progress << session.ProgressLine(d, options.explore.max_scans, done ? -1.0 : move.length_m,
                                       unreachable_now)
               << "\n" << std::flush;
    if (done) {
      // Done also when the last goals could not be reached: the report names the
      // frontiers left and why (frontiers_left, goals_given_up).
      status = "done";
      break;
    }
  }
  if (poses_estimated) session.SetReferencePoses("truth", true_sensor_poses);
  session.Finish(status, robot.path_length_m());
  const DenseModel& dense = session.explorer().dense();

  // Coverage of the true surfaces (simulation only), and the oracle's.
  if (args.score_coverage && dense.size() > 0) {
    sim::CoverageOptions coverage = args.coverage;
    // Two edges of the dense model's voxel: the scale at which the model is complete.
    coverage.tolerance_m = args.coverage_tolerance_m.value_or(2.0 * options.dense.voxel_size_m);
    if (std::find(coverage.curve_tolerances_m.begin(), coverage.curve_tolerances_m.end(),
                  coverage.tolerance_m) == coverage.curve_tolerances_m.end())
      coverage.curve_tolerances_m.push_back(coverage.tolerance_m);
    std::sort(coverage.curve_tolerances_m.begin(), coverage.curve_tolerances_m.end());
    coverage.Validate();
    const sim::SurfaceSamples samples = sim::SampleSurfaces(world.mesh, coverage);
    sim::CoverageScorer scorer(samples, coverage);
    dense.ForEachTile([&](const Cloud& tile) { scorer.AddPoints(tile); });  // tile by tile
    report.coverage = scorer.Coverage();
    report.coverage_curve = scorer.Curve();
    report.coverage_tolerance_m = coverage.tolerance_m;
    report.coverage_samples = static_cast<int>(samples.size());
    sim::OracleResult oracle;
    bool have_oracle = false;
    if (args.oracle) {
      const std::string file =
          args.oracle_cache_dir.empty()
              ? std::string()
              : (fs::path(args.oracle_cache_dir) /
                 (OracleKey(world, options.sensor, robot_options, coverage,
                            args.oracle_options, args.seed) +
                  ".bin"))
                    .string();
      have_oracle = !file.empty() && LoadOracle(file, samples.size(), &oracle);
      if (!have_oracle) {
        if (!args.quiet) progress << "coverage oracle: scanning from every reachable position\n";
        int last_pct = -1;
        oracle = sim::ComputeOracle(
            world, options.sensor, robot_options, samples, coverage, args.oracle_options,
            [&](int done, int total) {
              const int pct = 100 * done / std::max(total, 1);
              if (!args.quiet && pct / 10 != last_pct / 10) {
                progress << "  oracle " << done << "/" << total << " scans\n" << std::flush;
                last_pct = pct;
              }
            });
        have_oracle = oracle.status == sim::OracleStatus::kOk;
        if (have_oracle && !file.empty()) SaveOracle(file, oracle);
      }
      if (have_oracle) {
        report.coverage_oracle = oracle.coverage;
        report.coverage_oracle_curve = oracle.curve;
        report.oracle_positions = static_cast<int>(oracle.positions_xy.size());
      }
    }
    const std::vector<std::uint8_t> seeable =
        have_oracle ? oracle.covered : std::vector<std::uint8_t>{};
    const std::vector<std::uint8_t> covered = scorer.Covered();
    sim::WriteCoverageFigure(session.folder().FigurePath("coverage.png"), world, samples, covered,
                             scan_positions, seeable);
    WriteCoverageByRoom(session, world, samples, covered, seeable, options.explore.mode, &report);
  }
  report.room_score = ScoreRooms(world, report);
  report.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  session.WriteReport();
  out.report = report;
  if (!args.quiet)
    progress << "status " << report.status
             << (report.frontiers_unreached
                     ? " (" + std::to_string(report.frontiers_unreached) +
                           " frontiers could not be reached: see frontiers_left in report.json)"
                     : std::string())
             << ": " << report.scans << " scans, path "
             << std::setprecision(1) << report.path_length_m << " m, explored "
             << report.explored_area_m2 << " of " << report.reachable_free_area_m2 << " m^2 ("
             << std::lround(100.0 * report.explored_area_m2 /
                            std::max(report.reachable_free_area_m2, 1e-9))
             << "%)";
  if (!args.quiet && report.coverage >= 0) {
    progress << std::setprecision(3) << "\n  coverage " << report.coverage;
    if (report.coverage_oracle > 0)
      progress << " of oracle " << report.coverage_oracle << " ("
               << std::setprecision(1) << 100.0 * report.coverage / report.coverage_oracle << "%)";
    progress << " at " << std::setprecision(2) << report.coverage_tolerance_m << " m";
    progress << std::setprecision(1) << ", peak RSS " << report.peak_rss_mb << " MiB, voxel model peak "
             << report.voxel_model_peak_bytes / 1024.0 << " KiB";
    if (!report.coverage_by_room.empty()) {
      progress << "\n  worst rooms:";
      for (std::size_t i = 0; i < std::min<std::size_t>(3, report.coverage_by_room.size()); ++i) {
        const io::RunReport::RoomCoverage& c = report.coverage_by_room[i];
        progress << " " << c.name << " " << std::setprecision(0)
                 << 100.0 * (c.of_oracle >= 0 ? c.of_oracle : c.coverage) << "%";
      }
      progress << (report.coverage_oracle > 0 ? " of the oracle's" : "")
               << " (figures/coverage_rooms.svg)";
    }
  }
  if (!args.quiet && report.room_score.detected_rooms >= 0)
    progress << "\n  rooms against the true rooms: precision " << std::setprecision(3)
             << report.room_score.precision_room_mean << ", recall "
             << report.room_score.recall_room_mean << " (" << report.room_score.detected_rooms
             << " detected, " << report.room_score.true_rooms << " true)";
  if (!args.quiet) progress << session.PoseLines();
  if (!args.quiet)
    progress << "\n  report: " << (fs::path(args.out_dir) / "report.json").string()
             << "\n  figures: " << (fs::path(args.out_dir) / "figures").string() << "/\n";
  return out;
}

namespace {
// The commands; each one's options are in its --help, generated from its declarations.
const char* kUsage =
    "usage: roomex <command> [arguments] [options]\n"
    "\n"
    "commands:\n"
    "  explore              run a whole exploration in simulation\n"
    "  process DIR          run a recorded scan sequence through the same pipeline\n"
    "  serve --listen HOST:PORT --out DIR\n"
    "                       take scans from a robot's driver over TCP\n"
    "  feed DIR --to HOST:PORT\n"
    "                       stream a recorded sequence to serve, print the decisions\n"
    "  bench rooms DIR --out FILE.json\n"
    "                       score online room detection on floor plans\n"
    "  bench scale --out FILE.json\n"
    "                       time and memory per scan against building size, 3 modes\n"
    "  world generate --rooms N --seed S --out FILE.yaml\n"
    "                       write a seeded office floor of N rooms (with its true rooms)\n"
    "  help                 this text\n"
    "\n"
    "roomex <command> --help lists the command's options.\n";

int Explore(int argc, char** argv) {
  ExploreArgs a;
  a.world_path = "data/worlds/office.yaml";
  a.config_path = "configs/default.yaml";
  FlagReader f("explore",
               "Runs a whole exploration in simulation: scan, decide, drive, until the "
               "exploration is done or at its maximum of scans; writes a run folder "
               "(report.json, figures/, model/). Exit code 0 when done, 3 otherwise.");
  f.String("--world", "PATH", "YAML world, floor-plan PNG, STL, OBJ or OctoMap .bt/.ot "
                              "(default data/worlds/office.yaml)", &a.world_path)
      .String("--config", "PATH", "pipeline config (default configs/default.yaml)", &a.config_path)
      .Choice("--mode", "rooms: 2D between rooms, 3D inside; 2d: the 2D planner alone; "
                        "global3d: one 3D model of all (default: the config's)",
              ExploreModeChoices(), &a.mode)
      .Choice("--criterion", "when a room's 3D phase is done: seen (the paper's: no view "
                             "sees V_min unseen voxels) or density (nor samples V_min "
                             "surface voxels at nbv3d.target_spacing_m; default: the config's)",
              std::vector<std::pair<std::string, Nbv3dOptions::Criterion>>{
                  {"seen", Nbv3dOptions::Criterion::kSeen},
                  {"density", Nbv3dOptions::Criterion::kDensity}},
              &a.criterion)
      .String("--out", "DIR", "run folder (default runs/<timestamp>, runs/latest links it)",
              &a.out_dir)
      .Switch("--force", "overwrite a run folder that already holds files", &a.force, true)
      .Int("--max-scans", "N", "stop after N scans (default: the config's)", 1, 100000,
           &a.max_scans)
      .Int("--seed", "N", "seed of the simulated range noise (default 1)", 0, 4294967295L,
           &a.seed)
      .Switch("--no-scan-figures", "only the final figure, no figures/scan_NNN.svg",
              &a.figure_per_scan, false)
      .Switch("--no-coverage", "do not score the model against the true surfaces",
              &a.score_coverage, false)
      .Switch("--no-oracle", "score it, but skip the oracle (scans from everywhere)", &a.oracle,
              false)
      .Double("--coverage-tolerance", "M",
              "metres: a true surface sample within M of the model is covered (default 2 "
              "voxel edges of the dense model, 0.04 m)",
              {0.0, 1.0, /*lo_open=*/true}, &a.coverage_tolerance_m)
      .Double("--drift", "F",
              "odometry drift: the pipeline gets the odometry's poses, with F times a typical "
              "differential-drive base's error (1: 2% of the distance, 0.5 deg per sqrt(m), "
              "0.11 deg/m bias); 0 = the true poses (default)",
              {0.0, 20.0}, &a.drift)
      .Int("--drift-seed", "N", "seed of the odometry's error (default 1)", 0, 4294967295L,
           &a.drift_seed)
      .Choice("--register", "scan registration against the local map (default: the "
                            "config's, on with --drift)",
              std::vector<std::pair<std::string, bool>>{{"on", true}, {"off", false}},
              &a.register_scans)
      .Choice("--register-method", "registration by gicp, ndt or point_to_plane ICP (default: "
                                   "the config's, point_to_plane)",
              std::vector<std::pair<std::string, RegisterOptions::Method>>{
                  {"gicp", RegisterOptions::Method::kGicp},
                  {"ndt", RegisterOptions::Method::kNdt},
                  {"point_to_plane", RegisterOptions::Method::kPointToPlane}},
              &a.register_method)
      .Switch("--quiet", "no progress lines", &a.quiet);
  if (!f.Parse(argc, argv, 2)) return 0;
  if (a.out_dir.empty()) {
    a.out_dir = (fs::path("runs") / Timestamp()).string();
    a.latest_link = (fs::path("runs") / "latest").string();
  }
  return f.Run([&] { return RunSimulatedExploration(a, std::cout).report.status == "done" ? 0 : 3; });
}
}  // namespace

int Main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << kUsage;
    return 2;
  }
  const std::string cmd = argv[1];
  if (cmd == "help" || cmd == "--help" || cmd == "-h") {
    std::cout << kUsage;
    return 0;
  }
  try {
    if (cmd == "explore") return Explore(argc, argv);
    if (cmd == "process") return Process(argc, argv);
    if (cmd == "serve") return ServeMain(argc, argv);
    if (cmd == "feed") return FeedMain(argc, argv);
    if (cmd == "bench" && argc >= 3 && std::string(argv[2]) == "rooms") return BenchRooms(argc, argv);
    if (cmd == "bench" && argc >= 3 && std::string(argv[2]) == "scale") return BenchScale(argc, argv);
    if (cmd == "world" && argc >= 3 && std::string(argv[2]) == "generate") return WorldMain(argc, argv);
  } catch (const UsageError& e) {
    return ReportMisuse(e, std::cerr);
  } catch (const std::invalid_argument& e) {
    std::cerr << "roomex " << cmd << ": " << e.what() << "\n\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "roomex " << cmd << ": error: " << e.what() << "\n";
    return 1;
  }
  std::cerr << "roomex: unknown command '" << cmd << "'\n\n" << kUsage;
  return 2;
}

}  // namespace roomex::app

#include "apps/explore.h"

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "apps/bench_rooms.h"
#include "io/config.h"
#include "io/svg.h"
#include "sim/ground_truth.h"
#include "sim/robot.h"
#include "sim/scanner.h"
#include "sim/world.h"

namespace roomex::app {
namespace fs = std::filesystem;
namespace {

#ifndef ROOMEX_SOURCE_DIR
#define ROOMEX_SOURCE_DIR "."
#endif

}  // namespace

std::string Resolve(const std::string& path) {
  if (path.empty() || fs::exists(path)) return path;
  const fs::path alt = fs::path(ROOMEX_SOURCE_DIR) / path;
  return fs::exists(alt) ? alt.string() : path;
}

namespace {

// Grey boxes of the true world at scanner height: occupied cells merged into row runs.
std::vector<Eigen::AlignedBox2d> ContextBoxes(const sim::World& world, double z_m) {
  GridOptions go;
  go.resolution_m = 0.05;
  go.robot_radius_m = 0.0;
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

double TotalMs(const StageTimes& t) {
  double s = 0;
  for (const auto& [k, v] : t) s += v;
  return s;
}
}  // namespace

bool ParseInt(const std::string& s, long lo, long hi, long* out) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (errno || end == s.c_str() || *end != '\0' || v < lo || v > hi) return false;
  *out = v;
  return true;
}

ExploreOutcome RunSimulatedExploration(const ExploreArgs& args, std::ostream& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const sim::World world = sim::World::LoadAny(Resolve(args.world_path), args.floor_plan);
  PipelineOptions options;
  const std::string config = Resolve(args.config_path);
  if (!config.empty()) options = io::LoadPipelineConfig(config);
  if (args.mode) options.explore.mode = *args.mode;
  if (args.max_scans) options.explore.max_scans = *args.max_scans;
  options.Validate();
  if (options.explore.mode == ExploreMode::kGlobal3d)
    throw std::runtime_error(
        "--mode global3d is not built yet: the 3D stage comes in a later release; use "
        "--mode rooms or --mode 2d");

  ExploreOutcome out;
  out.run_dir = args.out_dir;
  io::RunFolder folder(args.out_dir, args.latest_link);
  sim::Scanner scanner(world.mesh, options.sensor, args.seed);
  sim::RobotOptions robot_options;
  robot_options.radius_m = options.grid.robot_radius_m;
  robot_options.height_m = options.slice.obstacle_max_m;
  robot_options.clearance_m = options.slice.obstacle_min_m;
  sim::Robot robot(world, robot_options);
  const sim::GroundTruth truth = sim::ComputeGroundTruth(
      world, options.sensor.mount_height_m, options.slice.half_band_m, 0.02);
  const auto context = ContextBoxes(world, options.sensor.mount_height_m);
  Explorer explorer(options);

  io::RunReport& report = out.report;
  report.mode = ToString(options.explore.mode);
  report.world = world.name;
  report.sensor = options.sensor.name;
  report.reachable_free_area_m2 = truth.reachable_free_area_m2;
  report.status = "max_scans";
  std::vector<Vec2> scan_positions;
  if (!args.quiet)
    progress << "roomex explore: world " << world.name << " (" << world.mesh.triangles.size()
             << " triangles), sensor " << options.sensor.name << ", mode "
             << ToString(options.explore.mode) << ", reachable free area "
             << std::fixed << std::setprecision(1) << truth.reachable_free_area_m2
             << " m^2\n  run folder: " << args.out_dir << "\n";

  for (int i = 0; i < options.explore.max_scans; ++i) {
    const Pose2 pose = robot.pose();
    const Scan scan = scanner.Take(sim::SensorPoseAt(pose, options.sensor), i, static_cast<double>(i));
    folder.WriteScan(scan);
    scan_positions.push_back(pose.xy());
    Decision d = explorer.ProcessScan(scan);
    report.scans = i + 1;
    report.times_per_scan.push_back(d.times_ms);
    int unreachable_now = 0;
    sim::Robot::MoveResult move;
    while (d.kind == Decision::Kind::kGoal) {
      move = robot.DriveTo(d.goal.xy());
      if (move.status == sim::Robot::MoveStatus::kArrived) break;
      ++unreachable_now;
      ++report.unreachable_goals;
      folder.AppendDecision(d, pose, std::string("unreachable: ") + ToString(move.plan_status));
      d = explorer.GoalUnreachable(d.goal.xy());
    }
    const bool done = d.kind == Decision::Kind::kExplorationDone;
    folder.AppendDecision(d, pose, done ? "done" : "arrived");
    const bool rooms_mode = options.explore.mode == ExploreMode::kRooms;
    if (rooms_mode) {
      // figures/rooms.svg: the rooms found so far over the explored map (paper Fig. 4).
      io::ExplorationFigure fig;
      char title[160];
      std::snprintf(title, sizeof(title), "%s - rooms after scan %d: %zu", world.name.c_str(), i + 1,
                    explorer.rooms().size());
      fig.title = title;
      fig.context_boxes = context;
      fig.explored = explorer.exploration_polygon().Regions();
      fig.boundary = explorer.exploration_polygon().BoundaryEdges();
      fig.rooms = explorer.rooms();
      fig.scan_positions = scan_positions;
      io::WriteExplorationSvg(folder.FigurePath("rooms.svg"), fig);
    }
    if (args.figure_per_scan || done) {
      io::ExplorationFigure fig;
      char title[160];
      std::snprintf(title, sizeof(title), "%s - scan %d - explored %.1f m^2", world.name.c_str(),
                    i + 1, d.explored_area_m2);
      fig.title = title;
      fig.context_boxes = context;
      fig.explored = explorer.exploration_polygon().Regions();
      fig.boundary = explorer.exploration_polygon().BoundaryEdges();
      fig.jump_edges = d.jump_edges;
      fig.candidates = d.nbv2d.candidates;
      fig.chosen = d.nbv2d.best;
      fig.robot_path = robot.trajectory();
      fig.scan_positions = scan_positions;
      fig.rooms = explorer.rooms();
      char name[32];
      std::snprintf(name, sizeof(name), "scan_%03d.svg", i + 1);
      if (args.figure_per_scan) io::WriteExplorationSvg(folder.FigurePath(name), fig);
      if (done) io::WriteExplorationSvg(folder.FigurePath("final.svg"), fig);
    }
    report.explored_area_m2 = d.explored_area_m2;
    report.jump_edges_left = d.open_jump_edges;
    report.frontiers_unreached = 0;
    for (const Candidate& c : d.nbv2d.candidates)
      report.frontiers_unreached += c.status == Candidate::Status::kBlocked ||
                                    c.status == Candidate::Status::kUnreachable;
    if (!args.quiet) {
      progress << "[scan " << std::setw(3) << i + 1 << "/" << options.explore.max_scans << "] "
               << std::fixed << std::setprecision(1) << "explored " << std::setw(6)
               << d.explored_area_m2 << " m^2 ("
               << std::setw(3) << std::lround(100.0 * d.explored_area_m2 /
                                              std::max(truth.reachable_free_area_m2, 1e-9))
               << "%)  frontiers " << std::setw(2) << d.open_jump_edges << "  ";
      if (done)
        progress << "done";
      else
        progress << "goal (" << d.goal.x_m << ", " << d.goal.y_m << ") " << move.length_m << " m";
      if (unreachable_now) progress << "  (" << unreachable_now << " goals unreachable)";
      for (const Room& r : d.new_rooms)
        progress << "  [room " << r.id << " detected: " << std::setprecision(1) << r.area_m2
                 << " m^2]";
      progress << "  " << std::setprecision(0) << TotalMs(d.times_ms) << " ms\n" << std::flush;
    }
    if (done) {
      // Stuck: the planner still had goals, but the robot could reach none of them.
      report.status = unreachable_now > 0 ? "stuck" : "done";
      break;
    }
  }
  report.path_length_m = robot.path_length_m();
  report.rooms = explorer.rooms();
  report.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  folder.WriteReport(report);
  if (!args.quiet)
    progress << "status " << report.status
             << (report.frontiers_unreached
                     ? " (" + std::to_string(report.frontiers_unreached) +
                           " frontiers could not be reached)"
                     : std::string())
             << ": " << report.scans << " scans, path "
             << std::setprecision(1) << report.path_length_m << " m, explored "
             << report.explored_area_m2 << " of " << report.reachable_free_area_m2 << " m^2 ("
             << std::lround(100.0 * report.explored_area_m2 /
                            std::max(report.reachable_free_area_m2, 1e-9))
             << "%)\n  report: " << (fs::path(args.out_dir) / "report.json").string()
             << "\n  figures: " << (fs::path(args.out_dir) / "figures").string() << "/\n";
  return out;
}

namespace {
const char* kUsage =
    "usage: roomex <command> [options]\n"
    "\n"
    "commands:\n"
    "  explore   run a whole exploration in simulation\n"
    "            [--world PATH]   YAML world, floor-plan PNG, STL or OBJ\n"
    "                             (default data/worlds/office.yaml)\n"
    "            [--config PATH]  pipeline config (default configs/default.yaml)\n"
    "            [--mode 2d|rooms|global3d]  (default 2d; rooms adds room detection)\n"
    "            [--out DIR]      run folder (default runs/<timestamp>, runs/latest links it)\n"
    "            [--max-scans N]  stop after N scans\n"
    "            [--seed N]       seed of the simulated range noise (default 1)\n"
    "            [--no-scan-figures]  only the final figure\n"
    "            [--quiet]        no progress lines\n"
    "  bench rooms DIR --out FILE.json   score online room detection on floor plans\n"
    "            (NAME.png with NAME_gt_segmentation.png; see --help of the command)\n"
    "  help      this text\n";


int Explore(int argc, char** argv) {
  ExploreArgs a;
  a.world_path = "data/worlds/office.yaml";
  a.config_path = "configs/default.yaml";
  for (int i = 2; i < argc; ++i) {
    const std::string k = argv[i];
    auto value = [&](std::string* v) {
      if (i + 1 >= argc) throw std::invalid_argument(k + " needs a value");
      *v = argv[++i];
    };
    std::string v;
    long n;
    if (k == "--world") {
      value(&a.world_path);
    } else if (k == "--config") {
      value(&a.config_path);
    } else if (k == "--out") {
      value(&a.out_dir);
    } else if (k == "--mode") {
      value(&v);
      ExploreMode m;
      if (!ParseExploreMode(v, &m))
        throw std::invalid_argument("--mode " + v + ": expected 2d, rooms or global3d");
      a.mode = m;
    } else if (k == "--max-scans") {
      value(&v);
      if (!ParseInt(v, 1, 100000, &n))
        throw std::invalid_argument("--max-scans " + v + ": expected a whole number 1..100000");
      a.max_scans = static_cast<int>(n);
    } else if (k == "--seed") {
      value(&v);
      if (!ParseInt(v, 0, 4294967295L, &n))
        throw std::invalid_argument("--seed " + v + ": expected a whole number >= 0");
      a.seed = static_cast<unsigned>(n);
    } else if (k == "--no-scan-figures") {
      a.figure_per_scan = false;
    } else if (k == "--quiet") {
      a.quiet = true;
    } else {
      throw std::invalid_argument("unknown option " + k);
    }
  }
  if (a.out_dir.empty()) {
    a.out_dir = (fs::path("runs") / Timestamp()).string();
    a.latest_link = (fs::path("runs") / "latest").string();
  }
  const ExploreOutcome o = RunSimulatedExploration(a, std::cout);
  return o.report.status == "done" ? 0 : 3;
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
    if (cmd == "bench" && argc >= 3 && std::string(argv[2]) == "rooms") return BenchRooms(argc, argv);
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

#include "apps/process.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "apps/flags.h"
#include "apps/session.h"
#include "io/config/config.h"

namespace roomex::app {
namespace fs = std::filesystem;

void FloorOptions::Validate() const {
  if (!(bin_m >= 0.005 && bin_m <= 1.0))
    throw std::invalid_argument("FloorOptions.bin_m: must be in [0.005, 1] m");
  if (!(min_below_sensor_m >= 0.0 && min_below_sensor_m <= 10.0))
    throw std::invalid_argument("FloorOptions.min_below_sensor_m: must be in [0, 10] m");
  if (!(min_fraction > 0.0 && min_fraction <= 1.0))
    throw std::invalid_argument("FloorOptions.min_fraction: must be in (0, 1]");
  if (min_points < 1) throw std::invalid_argument("FloorOptions.min_points: must be >= 1");
  if (!(layer_search_m >= 0.0 && layer_search_m <= 2.0))
    throw std::invalid_argument("FloorOptions.layer_search_m: must be in [0, 2] m");
}

const char* ToString(FloorStatus s) {
  switch (s) {
    case FloorStatus::kOk: return "ok";
    case FloorStatus::kNoPointsBelowSensor: return "no points below the sensor";
    case FloorStatus::kNoDenseLayer: return "no dense horizontal layer below the sensor";
  }
  return "?";
}

FloorEstimate EstimateFloorZ(const Scan& scan, const FloorOptions& options) {
  options.Validate();
  FloorEstimate e;
  if (!scan.points_sensor) return e;
  const Eigen::Isometry3f T = scan.T_world_sensor.cast<float>();
  const double top_m = scan.T_world_sensor.translation().z() - options.min_below_sensor_m;
  std::vector<double> z_m;
  for (const pcl::PointXYZ& p : *scan.points_sensor) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    const double z = (T * p.getVector3fMap()).z();
    if (z <= top_m) z_m.push_back(z);
  }
  e.points_below = static_cast<int>(z_m.size());
  if (z_m.empty()) return e;
  // Sparse bins (a map), so that one stray return far below costs nothing.
  std::map<long long, int> bins;
  auto bin_of = [&](double z) { return static_cast<long long>(std::floor(z / options.bin_m)); };
  for (double z : z_m) ++bins[bin_of(z)];
  int fullest = 0;
  for (const auto& [k, n] : bins) fullest = std::max(fullest, n);
  const double dense = std::max<double>(options.min_points, options.min_fraction * fullest);
  auto first = std::find_if(bins.begin(), bins.end(), [&](const auto& b) { return b.second >= dense; });
  if (first == bins.end()) {
    e.status = FloorStatus::kNoDenseLayer;
    return e;
  }
  const long long last_key = first->first + std::lround(options.layer_search_m / options.bin_m);
  long long peak = first->first;
  for (auto it = first; it != bins.end() && it->first <= last_key; ++it)
    if (it->second > bins[peak]) peak = it->first;
  // The floor: the median within one bin of the peak; its spread within two bins.
  std::vector<double> layer, wide;
  for (double z : z_m) {
    const long long d = std::llabs(bin_of(z) - peak);
    if (d <= 1) layer.push_back(z);
    if (d <= 2) wide.push_back(z);
  }
  std::sort(layer.begin(), layer.end());
  std::sort(wide.begin(), wide.end());
  e.status = FloorStatus::kOk;
  e.floor_z_m = layer[layer.size() / 2];
  e.layer_low_m = wide[wide.size() / 20];
  e.layer_high_m = wide[wide.size() - 1 - wide.size() / 20];
  e.layer_points = static_cast<int>(layer.size());
  return e;
}

namespace {

// Drops the returns nearer to the sensor than `min_range_m`: the configured sensor would
// not give them, and in recorded files they are the robot's own body or near-field noise
// (which would block the robot's own cell in the grid).
std::uint64_t DropNearReturns(Cloud* cloud, double min_range_m) {
  if (!cloud || min_range_m <= 0.0) return 0;
  const float r2 = static_cast<float>(min_range_m * min_range_m);
  const auto end = std::remove_if(cloud->points.begin(), cloud->points.end(),
                                  [&](const pcl::PointXYZ& p) { return p.getVector3fMap().squaredNorm() < r2; });
  const std::uint64_t dropped = static_cast<std::uint64_t>(cloud->points.end() - end);
  cloud->points.erase(end, cloud->points.end());
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());
  cloud->height = 1;
  return dropped;
}

fs::path Canonical(const std::string& p) {
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(fs::absolute(p), ec);
  return ec ? fs::absolute(p).lexically_normal() : c;
}

std::string SequenceName(const std::string& dir) {
  const fs::path c = Canonical(dir);
  return c.filename().empty() ? c.string() : c.filename().string();
}

// Writing into the folder being read would overwrite its scans and poses.txt.
void CheckOutIsNotInput(const std::string& out, const std::string& dir,
                        const std::string& scan_dir) {
  const fs::path o = Canonical(out);
  for (const fs::path& in : {Canonical(dir), Canonical(scan_dir)})
    if (o == in || o / "scans" == in)
      throw std::invalid_argument("--out " + out + ": is the sequence's own folder (" +
                                  in.string() + "); writing there would overwrite its scans");
}

std::string Fixed(double v, int digits) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}

// report.json with what only a replay knows, under "sequence".
void AddSequenceToReport(const std::string& run_dir, const ProcessOutcome& o,
                         const io::SequenceReader& reader, const std::string& dir) {
  const std::string path = (fs::path(run_dir) / "report.json").string();
  std::ifstream in(path);
  nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) throw std::runtime_error(path + ": cannot read back the report");
  nlohmann::json skipped = nlohmann::json::array();
  for (const SkippedScan& s : o.skipped)
    skipped.push_back({{"index", s.index}, {"path", s.path}, {"error", s.error}});
  j["sequence"] = {{"dir", dir},
                   {"scan_dir", reader.scan_dir()},
                   {"format", io::ToString(reader.scan_format())},
                   {"pose_source", io::ToString(o.pose_source)},
                   {"pose_note", o.pose_note},
                   {"world_z_offset_m", o.world_z_offset_m},
                   {"floor_note", o.floor_note},
                   {"register_note", o.register_note},
                   {"scans_in_sequence", o.scans_in_sequence},
                   {"near_returns_dropped", o.near_returns_dropped},
                   {"scans_skipped", static_cast<int>(o.skipped.size())},
                   {"skipped_scans", skipped}};
  io::WriteFileAtomic(path, j.dump(2) + "\n");
}

}  // namespace

ProcessOutcome ProcessSequence(const ProcessArgs& args, std::ostream& progress,
                               std::ostream& errors) {
  const auto t0 = std::chrono::steady_clock::now();
  args.floor.Validate();
  if (args.floor_auto && args.floor_z_m)
    throw std::invalid_argument("--floor auto and --floor-z: give one of them");
  if (args.max_scans && *args.max_scans < 1)
    throw std::invalid_argument("--max-scans: must be at least 1");
  if (args.out_dir.empty()) throw std::invalid_argument("ProcessArgs.out_dir: must not be empty");
  PipelineOptions options;
  const std::string config = Resolve(args.config_path);
  if (!config.empty()) options = io::LoadPipelineConfig(config);
  if (args.mode) options.explore.mode = *args.mode;
  options.Validate();

  io::SequenceOptions so;
  so.pose_source = args.pose_source;
  so.pose_file = args.pose_file;
  ProcessOutcome out;
  out.run_dir = args.out_dir;
  if (args.floor_z_m) {
    so.world_z_offset_m = -*args.floor_z_m;
    out.floor_note = "--floor-z " + Fixed(*args.floor_z_m, 3) + ": world shifted by " +
                     Fixed(so.world_z_offset_m, 3) + " m";
  }
  auto reader = std::make_unique<io::SequenceReader>(args.dir, so);
  CheckOutIsNotInput(args.out_dir, args.dir, reader->scan_dir());
  out.scans_in_sequence = static_cast<int>(reader->size());
  const std::size_t total =
      std::min<std::size_t>(reader->size(), args.max_scans ? *args.max_scans : reader->size());

  std::vector<SkippedScan> skipped;
  auto read = [&](std::size_t i) -> std::optional<io::SequenceScan> {
    try {
      io::SequenceScan s = reader->Read(i);
      out.near_returns_dropped += DropNearReturns(s.scan.points_sensor.get(), options.sensor.min_range_m);
      return s;
    } catch (const std::runtime_error& e) {  // FormatError, or a file that cannot be read
      skipped.push_back({static_cast<int>(i), reader->scan_paths()[i], e.what()});
      return std::nullopt;
    }
  };
  // --floor auto: the floor under the first readable scan; then the poses are read again
  // with the offset.
  std::string floor_warning;
  if (args.floor_auto) {
    for (std::size_t i = 0; i < total; ++i) {
      const std::optional<io::SequenceScan> s = read(i);
      if (!s) continue;
      const FloorEstimate f = EstimateFloorZ(s->scan, args.floor);
      if (f.status != FloorStatus::kOk)
        throw std::runtime_error(s->path + ": --floor auto: " + ToString(f.status) + " (" +
                                 std::to_string(f.points_below) + " points below the sensor)");
      so.world_z_offset_m = -f.floor_z_m;
      out.floor_note = "--floor auto: floor at z = " + Fixed(f.floor_z_m, 3) + " m under " +
                       fs::path(s->path).filename().string() + " (" +
                       std::to_string(f.layer_points) + " points in the layer, 90% within " +
                       Fixed(f.layer_low_m - f.floor_z_m, 2) + ".." +
                       Fixed(f.layer_high_m - f.floor_z_m, 2) + " m of it; sensor " +
                       Fixed(s->scan.T_world_sensor.translation().z() - f.floor_z_m, 2) +
                       " m above it): world shifted by " + Fixed(so.world_z_offset_m, 3) + " m";
      if (f.layer_high_m - f.floor_z_m > options.slice.obstacle_min_m)
        floor_warning = "the floor layer reaches " + Fixed(f.layer_high_m - f.floor_z_m, 2) +
                        " m above the floor (a tilted or noisy scanner), above "
                        "slice.obstacle_min_m = " + Fixed(options.slice.obstacle_min_m, 2) +
                        " m: those floor returns are obstacles; a config with a higher "
                        "slice.obstacle_min_m keeps them out";
      break;
    }
    if (out.floor_note.empty())
      throw std::runtime_error(args.dir + ": --floor auto: no scan could be read");
    reader = std::make_unique<io::SequenceReader>(args.dir, so);
    out.near_returns_dropped = 0;  // those scans are read again
    skipped.clear();
  }
  for (const io::SequenceReader::NotAFile& n : reader->not_files())
    skipped.push_back({-1, n.path, n.reason});
  out.world_z_offset_m = so.world_z_offset_m;
  out.pose_source = reader->pose_source();
  out.pose_note = reader->pose_note();
  if (args.register_scans) {
    options.registration.enabled = true;
    bool all_identity = reader->size() > 1;
    const Eigen::Isometry3d first = reader->poses().empty() ? Eigen::Isometry3d::Identity()
                                                            : reader->poses().front();
    for (const Eigen::Isometry3d& T : reader->poses())
      all_identity = all_identity && T.isApprox(first, 1e-9);
    if (all_identity) options.registration.odometry = false;
    out.register_note = std::string("register: ") + ToString(options.registration.method) +
                        (all_identity ? "; every pose is the same, so there is no odometry: each "
                                        "scan is seeded by the last one and searched over " +
                                            std::to_string(options.registration.yaw_seeds) +
                                            " headings"
                                      : "; seeded by the recorded poses as odometry");
  }
  // The reference poses, read like the sequence's own (the same floor offset).
  std::vector<Eigen::Isometry3d> reference;
  std::string reference_name;
  if (args.reference_poses) {
    io::SequenceOptions ro = so;
    ro.pose_source = *args.reference_poses;
    ro.pose_file = args.reference_pose_file;
    const io::SequenceReader ref(args.dir, ro);
    if (ref.size() != reader->size())
      throw std::runtime_error(args.dir + ": the reference poses (" + ref.pose_note() + ") cover " +
                               std::to_string(ref.size()) + " scans, the sequence " +
                               std::to_string(reader->size()));
    reference = ref.poses();
    reference_name = io::ToString(ref.pose_source());
  }

  SessionOptions session_options;
  session_options.out_dir = args.out_dir;
  session_options.existing =
      args.force ? io::ExistingRunFolder::kOverwrite : io::ExistingRunFolder::kRefuse;
  session_options.latest_link = args.latest_link;
  session_options.name = SequenceName(args.dir);
  session_options.figure_per_scan = args.figure_per_scan;
  session_options.export_models = args.export_models;
  session_options.pose_figure = options.registration.enabled || !reference.empty();
  Session session(options, session_options);
  if (!args.quiet)
    progress << "roomex process: " << args.dir << ": " << reader->size() << " "
             << io::ToString(reader->scan_format()) << " scans in " << reader->scan_dir()
             << "\n  poses: " << out.pose_note << "\n  floor: "
             << (out.floor_note.empty() ? "as recorded (z = 0 is the floor)" : out.floor_note)
             << (out.register_note.empty() ? "" : "\n  " + out.register_note)
             << "\n  mode " << ToString(options.explore.mode) << ", sensor "
             << options.sensor.name << ", run folder " << args.out_dir << "\n"
             << (floor_warning.empty() ? "" : "  note: " + floor_warning + "\n") << std::flush;
  if (!floor_warning.empty()) out.floor_note += "; " + floor_warning;

  std::vector<Vec2> positions;
  std::vector<Eigen::Isometry3d> reference_used;  // of the scans the pipeline accepted
  double path_m = 0.0;
  bool last_done = false;
  bool floor_checked = args.floor_auto || args.floor_z_m.has_value();
  for (std::size_t i = 0; i < total; ++i) {
    const std::optional<io::SequenceScan> s = read(i);
    if (!s) {
      errors << "roomex process: scan " << i + 1 << "/" << total << " skipped: "
             << skipped.back().error << "\n" << std::flush;
      continue;
    }
    if (!floor_checked) {
      // roomex's bands are heights above z = 0: say so when the recording's floor is not there.
      floor_checked = true;
      const FloorEstimate f = EstimateFloorZ(s->scan, args.floor);
      if (f.status == FloorStatus::kOk && std::abs(f.floor_z_m) > 0.25) {
        out.floor_note = "as recorded, but the floor under " +
                         fs::path(s->path).filename().string() + " looks to be at z = " +
                         Fixed(f.floor_z_m, 2) + " m (--floor auto or --floor-z would shift it to 0)";
        if (!args.quiet) progress << "  note: " << out.floor_note << "\n";
      }
    }
    const Pose2 robot = RobotPoseOf(s->scan.T_world_sensor);
    if (!positions.empty()) path_m += (robot.xy() - positions.back()).norm();
    positions.push_back(robot.xy());
    const Decision d = session.Process(s->scan, robot);
    if (!d.scan_refused && i < reference.size()) reference_used.push_back(reference[i]);
    session.Settle(d, robot, "recorded", positions);
    last_done = d.kind == Decision::Kind::kExplorationDone;
    if (!args.quiet)
      progress << session.ProgressLine(d, static_cast<int>(total), -1.0, 0) << "\n" << std::flush;
  }
  out.skipped = skipped;
  const std::string status = total < reader->size() ? "max_scans"
                             : last_done            ? "done"
                                                    : "sequence_end";
  if (!reference.empty()) session.SetReferencePoses(reference_name, reference_used);
  session.Finish(status, path_m);
  io::RunReport& report = session.report();
  report.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  session.WriteReport();
  AddSequenceToReport(args.out_dir, out, *reader, args.dir);
  out.report = report;
  if (!args.quiet) {
    int rooms_3d = 0;
    for (const RoomProgress& p : report.room_progress) rooms_3d += p.status == RoomProgress::Status::kDone;
    progress << "status " << report.status << ": " << report.scans << " of " << reader->size()
             << " scans";
    if (!skipped.empty()) progress << " (" << skipped.size() << " unreadable, skipped)";
    progress << ", explored " << Fixed(report.explored_area_m2, 1) << " m^2, "
             << CountRoomsOfTheirOwn(report.rooms) << " rooms (" << rooms_3d << " closed in 3D, "
             << report.scans_3d << " scans on 3D goals), dense model " << report.dense_points
             << " points";
    if (out.near_returns_dropped)
      progress << "; " << out.near_returns_dropped << " returns nearer than sensor.min_range_m = "
               << Fixed(options.sensor.min_range_m, 2) << " m dropped";
    progress << session.PoseLines();
    progress << "\n  report: " << (fs::path(args.out_dir) / "report.json").string()
             << "\n  figures: " << (fs::path(args.out_dir) / "figures").string() << "/\n";
  }
  if (!skipped.empty()) {
    errors << "roomex process: " << skipped.size() << " of " << reader->size()
           << " scans could not be read and were skipped:";
    for (const SkippedScan& s : skipped) errors << "\n  " << s.path;
    errors << "\n" << std::flush;
  }
  return out;
}

int Process(int argc, char** argv) {
  ProcessArgs a;
  a.config_path = "configs/default.yaml";
  FlagReader f("process",
               "Runs a recorded scan sequence (PCD, PLY or 3DTK scans with their poses) "
               "through the same pipeline as explore and writes the same run folder; each "
               "scan's robot pose is the scan's own. Unreadable scans are skipped and named "
               "(exit code 1); misuse is exit code 2.");
  f.Positional("DIR", "the recorded sequence (or a run folder)", &a.dir)
      .String("--out", "DIR",
              "the run folder, not DIR (default runs/<timestamp>, runs/latest links it)",
              &a.out_dir)
      .Switch("--force", "overwrite a run folder that already holds files", &a.force, true)
      .String("--config", "PATH", "pipeline config (default configs/default.yaml)",
              &a.config_path)
      .Choice("--mode", "overrides the config's explore.mode", ExploreModeChoices(), &a.mode)
      .Int("--max-scans", "N", "process at most N scans (default all)", 1, 100000, &a.max_scans)
      .Choice("--pose-source", "where the poses come from (default auto)", PoseSourceChoices(),
              &a.pose_source)
      .String("--pose-file", "PATH",
              "KITTI or TUM pose file, with --pose-source auto, kitti or tum (default: looked "
              "for beside the scans)",
              &a.pose_file)
      .Double("--floor-z", "M", "the floor's z in the recording: the world is shifted by -M",
              {-1000, 1000}, &a.floor_z_m)
      .Choice("--floor", "estimate the floor from the first readable scan and shift it to z = 0 "
                         "(or give it: --floor-z M)",
              std::vector<std::string>{"auto"}, [&](const std::string&) { a.floor_auto = true; })
      .Switch("--no-scan-figures", "only the final figures, no figures/scan_NNN.svg",
              &a.figure_per_scan, false)
      .Switch("--register", "register each scan against the scans before it (PCL "
                            "point-to-plane ICP by default, register.method), seeded by the "
                            "recorded poses; poses that are all the same are taken as none",
              &a.register_scans, true)
      .Choice("--reference-poses", "measure the poses used against these (another pose source "
                                   "of the same sequence, e.g. 3dtk for the .frames)",
              PoseSourceChoices(), &a.reference_poses)
      .String("--reference-pose-file", "PATH", "the reference's KITTI or TUM file",
              &a.reference_pose_file)
      .Switch("--quiet", "no header, progress or summary lines", &a.quiet);
  if (!f.Parse(argc, argv, 2)) return 0;
  if (!a.pose_file.empty() && a.pose_source != io::PoseSource::kAuto &&
      a.pose_source != io::PoseSource::kKitti && a.pose_source != io::PoseSource::kTum)
    throw f.Misuse("--pose-file is read with --pose-source auto, kitti or tum, not " +
                   std::string(io::ToString(a.pose_source)));
  if (a.out_dir.empty()) {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    std::ostringstream stamp;
    stamp << std::put_time(&tm, "%Y%m%d-%H%M%S");
    a.out_dir = (fs::path("runs") / stamp.str()).string();
    a.latest_link = (fs::path("runs") / "latest").string();
  }
  return f.Run([&] { return ProcessSequence(a, std::cout, std::cerr).ExitCode(); });
}

}  // namespace roomex::app

#include "apps/session.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "io/formats/model_export.h"
#include "io/formats/octomap_export.h"
#include "io/formats/pcd.h"
#include "io/report/voxel_figure.h"

namespace roomex::app {

double PeakRssMb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  return 0.0;
}

void ResetPeakRss() {
  // Linux >= 4.0: "5" resets VmHWM to the current RSS, so that one run's peak is its
  // own even when several runs share a process (the tests).
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
}

namespace {
double TotalMs(const StageTimes& t) {
  double s = 0;
  for (const auto& [k, v] : t) s += v;
  return s;
}
}  // namespace

Session::Session(const PipelineOptions& options, const SessionOptions& session)
    : session_(session) {
  ResetPeakRss();
  if (session.claim_run_folder) lock_ = io::ClaimRunFolder(session.out_dir, session.existing);
  folder_ = std::make_unique<io::RunFolder>(session.out_dir, session.latest_link);
  // The scan store keeps poses only: the points are read back from scans/*.pcd, which
  // the run folder writes anyway (one copy of each scan on disk, not two).
  if (session.scan_store_on_disk && session.write_scans)
    explorer_ = std::make_unique<Explorer>(
        options, ScanStore([folder = folder_.get()](const Scan& meta) {
          return io::ReadPcd(folder->ScanPath(meta.id)).points_sensor;
        }));
  else
    explorer_ = std::make_unique<Explorer>(
        options, session.scan_store_on_disk
                     ? (std::filesystem::path(session.out_dir) / "store").string()
                     : std::string());
  report_.mode = ToString(options.explore.mode);
  report_.world = session.name;
  report_.sensor = options.sensor.name;
  report_.reachable_free_area_m2 = session.reachable_free_area_m2;
  report_.status = "running";
  // The dense model's tiles wait on disk while the robot is away from them (removed with
  // the session: the exports are model/dense.ply and .pcd).
  if (session.scan_store_on_disk) {
    dense_tiles_ = std::make_unique<io::DenseTileFiles>(
        (std::filesystem::path(session.out_dir) / "dense_tiles").string());
    explorer_->SetDenseTileStore(dense_tiles_.get());
  }
  if (session.export_models)
    explorer_->OnRoomDone([this](const Room& room, const VoxelModel& model,
                                 const Nbv3dResult& last) {
      // model/room_<id>.ot and a Fig. 5 picture, written before the model is released.
      std::vector<VoxelIndex> candidates;
      for (const Candidate3d& c : last.candidates) candidates.push_back(c.voxel);
      const std::string id = std::to_string(room.id);
      io::WriteColorTree(folder_->ModelPath("room_" + id + ".ot"), model, candidates);
      io::VoxelFigureOptions fo;
      fo.title = session_.name + " - room " + id + " when closed: U " +
                 std::to_string(last.unseen) + ", PP " +
                 std::to_string(last.potential_positions) + ", PS " +
                 std::to_string(last.potential_seen);
      io::WriteVoxelFigureSvg(folder_->FigurePath("room_" + id + "_voxels.svg"), model, &last,
                              fo);
    });
}

Session::~Session() {
  if (dense_tiles_) {
    explorer_.reset();  // the model goes first: it may still name its tiles
    std::error_code ec;
    std::filesystem::remove_all(dense_tiles_->dir(), ec);
  }
}

Decision Session::Process(const Scan& scan, const Pose2& robot) {
  // A scan that cannot enter the map (a pose out of bounds) is answered, counted and
  // listed, and changes nothing: not even the run folder's scans/.
  if (std::string why = explorer_->CheckScan(scan); !why.empty()) {
    report_.refused_scans.push_back({scan.id, why});
    Decision d = explorer_->Replan(scan.id, why + "; scan refused, map unchanged; ");
    d.scan_refused = true;
    return d;
  }
  if (session_.write_scans) {
    try {
      folder_->WriteScan(scan);
    } catch (const std::runtime_error& e) {
      // A full disk: the scan cannot be kept (its points would be read back from there),
      // so it is not used, and the report says which scan was lost and why.
      const std::string why = "scan " + std::to_string(scan.id) + ": not written: " + e.what();
      report_.refused_scans.push_back({scan.id, why});
      Decision d = explorer_->Replan(scan.id, why + "; scan not used; ");
      d.scan_refused = true;
      return d;
    }
  }
  scan_positions_.push_back(robot.xy());
  Decision d;
  try {
    d = explorer_->ProcessScan(scan);
  } catch (const std::exception& e) {
    // Bounded input should never get here; if it does, the session goes on without it.
    const std::string why = "scan " + std::to_string(scan.id) + ": failed in the pipeline: " +
                            e.what();
    report_.refused_scans.push_back({scan.id, why});
    d = explorer_->Replan(scan.id, why + "; skipped; ");
    d.scan_refused = true;
    return d;
  }
  report_.far_points_dropped += d.far_points_dropped;
  ++report_.scans;
  const bool registered = d.registration.status != RegisterResult::Status::kDisabled;
  report_.poses_reported.push_back(scan.T_world_sensor);
  report_.poses_used.push_back(registered ? d.registration.T_world_sensor : scan.T_world_sensor);
  if (registered) ++report_.registration_status[ToString(d.registration.status)];
  if (registered && d.registration.map_points > 0)
    report_.registration_distances_m.emplace_back(d.registration.median_distance_seed_m,
                                                  d.registration.median_distance_m);
  if (session_.pose_figure) {
    // Every k-th return within 5 cm of the sensor's horizontal plane, for the pose figure.
    std::vector<Eigen::Vector3f> band;
    if (scan.points_sensor) {
      std::size_t in_band = 0;
      for (const pcl::PointXYZ& p : *scan.points_sensor) in_band += std::abs(p.z) <= 0.05f;
      const std::size_t step = std::max<std::size_t>(1, in_band / pose_figure_quota_);
      std::size_t k = 0;
      for (const pcl::PointXYZ& p : *scan.points_sensor)
        if (std::abs(p.z) <= 0.05f && std::isfinite(p.x) && k++ % step == 0)
          band.push_back(p.getVector3fMap());
    }
    pose_figure_total_ += band.size();
    band_points_sensor_.push_back(std::move(band));
    if (pose_figure_total_ > kPoseFigurePoints) {
      pose_figure_total_ = 0;
      for (auto& points : band_points_sensor_) {
        std::size_t kept = 0;
        for (std::size_t i = 0; i < points.size(); i += 2) points[kept++] = points[i];
        points.resize(kept);
        pose_figure_total_ += kept;
      }
      pose_figure_quota_ = std::max<std::size_t>(4, pose_figure_quota_ / 2);
    }
  }
  report_.times_per_scan.push_back(d.times_ms);
  if (d.has_nbv3d && d.room >= 0 && session_.figure_per_scan && explorer_->voxel_model()) {
    io::VoxelFigureOptions fo;
    fo.title = session_.name + " - room " + std::to_string(d.room) + " after scan " +
               std::to_string(report_.scans) + ": U " + std::to_string(d.nbv3d.unseen) +
               ", PP " + std::to_string(d.nbv3d.potential_positions) + ", PS " +
               std::to_string(d.nbv3d.potential_seen);
    char name[48];
    std::snprintf(name, sizeof(name), "voxels_scan_%03d.svg", report_.scans);
    io::WriteVoxelFigureSvg(folder_->FigurePath(name), *explorer_->voxel_model(), &d.nbv3d, fo);
  }
  return d;
}

Decision Session::GoalUnreachable(const Decision& failed, const Pose2& robot,
                                  const std::string& why) {
  ++report_.unreachable_goals;
  folder_->AppendDecision(failed, robot, "unreachable: " + why);
  return explorer_->GoalUnreachable(failed.goal.xy(), why);
}

void Session::Settle(const Decision& d, const Pose2& robot, const std::string& outcome,
                     const std::vector<Vec2>& path) {
  try {
    SettleAndDraw(d, robot, outcome, path);
  } catch (const std::runtime_error& e) {
    // A decision line or a figure that cannot be written (a full disk) does not stop the
    // session; the report lists what was lost.
    report_.write_errors.push_back(e.what());
  }
}

void Session::SettleAndDraw(const Decision& d, const Pose2& robot, const std::string& outcome,
                            const std::vector<Vec2>& path) {
  folder_->AppendDecision(d, robot, outcome);
  report_.scans_3d += d.kind == Decision::Kind::kGoal && d.planner == Decision::Planner::k3d;
  report_.explored_area_m2 = d.explored_area_m2;
  report_.jump_edges_left = d.open_jump_edges;
  report_.frontiers_unreached = 0;
  report_.frontiers_left.clear();
  const Explorer& e = *explorer_;
  for (const Candidate& c : d.nbv2d.candidates) {
    if (c.status != Candidate::Status::kBlocked && c.status != Candidate::Status::kUnreachable)
      continue;
    ++report_.frontiers_unreached;
    io::RunReport::FrontierLeft f;
    f.candidate_world = c.position_world;
    if (c.status == Candidate::Status::kBlocked) {
      f.why = "blocked: no cell in front of it where the robot fits";
    } else {
      f.why = "unreachable: no path to it on the inflated grid (a passage narrower than the robot)";
      for (const GivenUpGoal& g : e.given_up())  // a goal given up there says more
        if ((g.goal_world - c.position_world).norm() <= e.options().nbv2d.visited_radius_m)
          f.why = g.why;
    }
    report_.frontiers_left.push_back(std::move(f));
  }
  report_.goals_given_up = e.given_up();
  const bool done = d.kind == Decision::Kind::kExplorationDone;
  const int n = report_.scans;
  if (e.options().explore.mode == ExploreMode::kRooms) {
    // figures/rooms.svg is the whole building: redrawn at most every kRoomsFigureEvery
    // (on a 256-room floor, drawing it after every scan took a third of the run), at the
    // end, and by Finish if the last scans were not drawn yet.
    rooms_figure_stale_ = true;
    const auto now = std::chrono::steady_clock::now();
    if (done || rooms_figure_at_ == std::chrono::steady_clock::time_point() ||
        now - rooms_figure_at_ >= kRoomsFigureEvery)
      WriteRoomsFigure();
  }
  if (session_.figure_per_scan || done) {
    io::ExplorationFigure fig;
    char title[200];
    std::snprintf(title, sizeof(title), "%s - scan %d - explored %.1f m^2",
                  session_.name.c_str(), n, d.explored_area_m2);
    fig.title = title;
    fig.context_boxes = session_.context_boxes;
    fig.explored = e.exploration_polygon().Regions();
    fig.boundary = e.exploration_polygon().BoundaryEdges();
    fig.jump_edges = d.jump_edges;
    fig.candidates = d.nbv2d.candidates;
    fig.chosen = d.nbv2d.best;
    fig.robot_path = path;
    fig.scan_positions = scan_positions_;
    fig.rooms = e.rooms();
    char name[32];
    std::snprintf(name, sizeof(name), "scan_%03d.svg", n);
    if (session_.figure_per_scan) io::WriteExplorationSvg(folder_->FigurePath(name), fig);
    if (done) io::WriteExplorationSvg(folder_->FigurePath("final.svg"), fig);
  }
}

void Session::WriteRoomsFigure() {
  // figures/rooms.svg: the rooms found so far over the explored map (paper Fig. 4).
  const Explorer& e = *explorer_;
  io::ExplorationFigure fig;
  char title[200];
  std::snprintf(title, sizeof(title), "%s - rooms after scan %d: %zu", session_.name.c_str(),
                report_.scans, CountRoomsOfTheirOwn(e.rooms()));
  fig.title = title;
  fig.context_boxes = session_.context_boxes;
  fig.explored = e.exploration_polygon().Regions();
  fig.boundary = e.exploration_polygon().BoundaryEdges();
  fig.rooms = e.rooms();
  fig.scan_positions = scan_positions_;
  rooms_figure_at_ = std::chrono::steady_clock::now();
  io::WriteExplorationSvg(folder_->FigurePath("rooms.svg"), fig);
  rooms_figure_stale_ = false;  // (a failed write is tried again by Finish)
}

std::string Session::ProgressLine(const Decision& d, int max_scans, double move_m,
                                  int unreachable_now) const {
  std::ostringstream os;
  os << "[scan " << std::setw(3) << report_.scans;
  if (max_scans > 0) os << "/" << max_scans;
  os << "] " << std::fixed
     << std::setprecision(1) << "explored " << std::setw(6) << d.explored_area_m2 << " m^2";
  if (report_.reachable_free_area_m2 > 0)
    os << " (" << std::setw(3)
       << std::lround(100.0 * d.explored_area_m2 / report_.reachable_free_area_m2) << "%)";
  os << "  frontiers " << std::setw(2) << d.open_jump_edges << "  ";
  if (d.has_nbv3d)
    os << (d.room >= 0 ? "room " + std::to_string(d.room) + " " : std::string()) << "U "
       << d.nbv3d.unseen << " PP " << d.nbv3d.potential_positions << " PS "
       << d.nbv3d.potential_seen << "  ";
  for (int r : d.rooms_done) os << "[room " << r << " done] ";
  if (d.kind == Decision::Kind::kExplorationDone)
    os << "done";
  else
  {
    os << ToString(d.planner) << " goal (" << d.goal.x_m << ", " << d.goal.y_m << ")";
    if (move_m >= 0) os << " " << move_m << " m";
  }
  if (unreachable_now) os << "  (" << unreachable_now << " goals unreachable)";
  for (const Room& r : d.new_rooms)
    os << "  [room " << r.id << " detected: " << std::setprecision(1) << r.area_m2 << " m^2]";
  os << "  " << std::setprecision(0) << TotalMs(d.times_ms) << " ms";
  return os.str();
}

void Session::Finish(const std::string& status, double path_length_m) {
  const Explorer& e = *explorer_;
  report_.status = status;
  report_.path_length_m = path_length_m;
  report_.rooms = e.rooms();
  if (e.options().explore.mode == ExploreMode::kRooms)
    report_.explored_outside_rooms_m2 = ExploredAreaOutsideRoomsM2(e.grid(), e.rooms());
  report_.room_progress = e.room_progress();
  report_.voxel_model_peak_bytes = e.peak_voxel_bytes();
  report_.dense_points = e.dense().CountPoints();
  report_.dense_model_bytes = e.dense().MemoryBytes();
  report_.memory_peak_bytes = e.peak_memory_bytes();
  report_.dense_tiles_spilled = e.dense().tiles_spilled();
  report_.dense_tiles_appended = e.dense().tiles_appended();
  report_.dense_tiles_compacted = e.dense().tiles_compacted();
  report_.dense_points_saturated = e.dense().points_saturated();
  report_.peak_rss_exploration_mb = PeakRssMb();
  if (rooms_figure_stale_) {
    try {
      WriteRoomsFigure();
    } catch (const std::runtime_error& err) {
      report_.write_errors.push_back(err.what());
    }
  }
  if (session_.export_models && e.dense().size() > 0) {
    io::WriteDenseModel(e.dense(), folder_->ModelPath("dense.ply"), folder_->ModelPath("dense.pcd"));
    io::WriteBuildingOccupancy(e.scans(), e.options().voxel, e.ExploredBounds(),
                               folder_->ModelPath("building.ot"),
                               folder_->ModelPath("building.bt"));
    report_.files = {{"dense_ply", "model/dense.ply"},
                     {"dense_pcd", "model/dense.pcd"},
                     {"building_ot", "model/building.ot"},
                     {"building_bt", "model/building.bt"}};
    for (std::size_t r = 0; r < report_.room_progress.size(); ++r)
      if (report_.room_progress[r].status == RoomProgress::Status::kDone)
        report_.files["room_" + std::to_string(r) + "_ot"] =
            "model/room_" + std::to_string(r) + ".ot";
  }
  if (!reference_poses_.empty()) {
    report_.pose_reference = reference_name_;
    report_.pose_errors["reported_vs_" + reference_name_] =
        ComputeTrajectoryError(report_.poses_reported, reference_poses_);
    if (!report_.registration_status.empty())
      report_.pose_errors["used_vs_" + reference_name_] =
          ComputeTrajectoryError(report_.poses_used, reference_poses_);
  }
  try {
    if (!report_.registration_status.empty()) {
      io::WriteKittiPoses(folder_->ModelPath("poses_registered.txt"), report_.poses_used);
      report_.files["poses_registered"] = "model/poses_registered.txt";
      if (!reference_poses_.empty()) {  // beside them, what they are measured against
        const std::string name = "poses_" + reference_name_;
        io::WriteKittiPoses(folder_->ModelPath(name + ".txt"), reference_poses_);
        report_.files[name] = "model/" + name + ".txt";
      }
    }
    if (session_.pose_figure) WritePoseFigure();
  } catch (const std::runtime_error& err) {
    report_.write_errors.push_back(err.what());
  }
  report_.peak_rss_mb = PeakRssMb();
  if (session_.scan_store_on_disk) {
    std::error_code ec;
    std::filesystem::remove_all(std::filesystem::path(session_.out_dir) / "store", ec);
  }
}

void Session::WriteReport() const { folder_->WriteReport(report_); }

std::string Session::PoseLines() const {
  std::string out;
  char line[240];
  for (const auto& [name, e] : report_.pose_errors) {
    std::snprintf(line, sizeof(line),
                  "\n  pose error, %s: RMSE %.3f m, %.2f deg (heading %.2f); max %.3f m, %.2f deg",
                  name.c_str(), e.rmse_m, e.rmse_rot_deg, e.rmse_yaw_deg, e.max_m, e.max_rot_deg);
    out += line;
  }
  std::string counts;
  for (const auto& [status_name, n] : report_.registration_status)
    counts += (counts.empty() ? "" : ", ") + status_name + " " + std::to_string(n);
  if (counts.empty()) return out;
  std::vector<double> seed, used;
  for (const auto& [a, b] : report_.registration_distances_m) {
    seed.push_back(a);
    used.push_back(b);
  }
  std::snprintf(line, sizeof(line),
                "; median distance of a scan to the map %.3f m at its reported pose, %.3f m at "
                "the pose used (figures/poses.svg)",
                io::Quantile(seed, 0.5), io::Quantile(used, 0.5));
  return out + "\n  registration: " + counts + line;
}

void Session::SetReferencePoses(const std::string& name, std::vector<Eigen::Isometry3d> poses) {
  reference_name_ = name;
  reference_poses_ = std::move(poses);
}

void Session::WritePoseFigure() {
  auto panel = [&](const std::string& title, const std::vector<Eigen::Isometry3d>& poses) {
    io::PointMapPanel p;
    p.title = title;
    for (std::size_t i = 0; i < poses.size() && i < band_points_sensor_.size(); ++i) {
      const Eigen::Isometry3f T = poses[i].cast<float>();
      for (const Eigen::Vector3f& q : band_points_sensor_[i])
        p.points_world.push_back((T * q).head<2>().cast<double>());
      p.scan_positions.push_back(poses[i].translation().head<2>());
    }
    return p;
  };
  std::vector<io::PointMapPanel> panels;
  auto error_text = [&](const std::string& key) {
    const auto it = report_.pose_errors.find(key);
    if (it == report_.pose_errors.end()) return std::string();
    char buf[120];
    std::snprintf(buf, sizeof(buf), " (error RMSE %.3f m, %.2f deg)", it->second.rmse_m,
                  it->second.rmse_yaw_deg);
    return std::string(buf);
  };
  panels.push_back(panel("reported poses" + error_text("reported_vs_" + reference_name_),
                         report_.poses_reported));
  if (!report_.registration_status.empty())
    panels.push_back(panel("registered poses" + error_text("used_vs_" + reference_name_),
                           report_.poses_used));
  if (!reference_poses_.empty()) panels.push_back(panel(reference_name_ + " poses", reference_poses_));
  io::WritePointMapsSvg(folder_->FigurePath("poses.svg"),
                        session_.name + ": the scans at scanner height, placed by each set of poses",
                        panels);
}

}  // namespace roomex::app

#include "io/report/run_folder.h"

#include "io/formats/pcd.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace roomex::io {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
json PoseJson(const Pose2& p) { return {{"x_m", p.x_m}, {"y_m", p.y_m}, {"yaw_rad", p.yaw_rad}}; }
json XyJson(const Vec2& p) { return json::array({p.x(), p.y()}); }
}  // namespace

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

std::map<std::string, TimingSummary> SummarizeTimes(const std::vector<StageTimes>& per_scan) {
  std::map<std::string, std::vector<double>> by_stage;
  for (const StageTimes& t : per_scan)
    for (const auto& [stage, ms] : t) by_stage[stage].push_back(ms);
  std::map<std::string, TimingSummary> out;
  for (const auto& [stage, v] : by_stage) {
    TimingSummary s;
    s.samples = static_cast<int>(v.size());
    s.median_ms = Quantile(v, 0.5);
    s.p95_ms = Quantile(v, 0.95);
    s.max_ms = *std::max_element(v.begin(), v.end());
    out[stage] = s;
  }
  return out;
}

RunFolderLock::RunFolderLock(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create the run folder: " + ec.message());
  const std::string path = (fs::path(dir) / kFileName).string();
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw std::runtime_error(path + ": cannot open the run folder's lock: " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char holder[32] = {0};
    const ssize_t n = ::pread(fd_, holder, sizeof(holder) - 1, 0);
    ::close(fd_);
    fd_ = -1;
    std::string who = n > 0 ? std::string(holder, static_cast<std::size_t>(n)) : std::string();
    while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
    if (err == EWOULDBLOCK)
      throw std::runtime_error(dir + ": the run folder is in use by another roomex process" +
                               (who.empty() ? std::string() : " (pid " + who + ")") +
                               "; give each run its own --out");
    throw std::runtime_error(path + ": cannot lock the run folder: " + std::strerror(err));
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    const ssize_t w = ::pwrite(fd_, pid.data(), pid.size(), 0);
    (void)w;  // the pid is only for the message of a second process
  }
}

RunFolderLock::~RunFolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the flock
}

std::unique_ptr<RunFolderLock> ClaimRunFolder(const std::string& dir, ExistingRunFolder existing) {
  auto lock = std::make_unique<RunFolderLock>(dir);
  std::error_code ec;
  std::vector<fs::path> entries;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != RunFolderLock::kFileName) entries.push_back(e.path());
  if (ec) throw std::runtime_error(dir + ": cannot list the run folder: " + ec.message());
  if (entries.empty() || existing == ExistingRunFolder::kKeep) return lock;
  if (existing == ExistingRunFolder::kRefuse)
    throw std::runtime_error(dir + ": the run folder is not empty (" +
                             std::to_string(entries.size()) +
                             " entries, e.g. " + entries.front().filename().string() +
                             "); use --force to overwrite it, or choose another --out");
  for (const fs::path& p : entries) {
    fs::remove_all(p, ec);
    if (ec) throw std::runtime_error(p.string() + ": cannot remove: " + ec.message());
  }
  return lock;
}

RunFolder::RunFolder(const std::string& dir, const std::string& latest_link) : dir_(dir) {
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "scans", ec);
  if (!ec) fs::create_directories(fs::path(dir) / "figures", ec);
  if (ec) throw std::runtime_error(dir + ": cannot create the run folder: " + ec.message());
  poses_.open((fs::path(dir) / "scans" / "poses.txt").string());
  decisions_.open((fs::path(dir) / "decisions.jsonl").string());
  if (!poses_ || !decisions_) throw std::runtime_error(dir + ": cannot write into the run folder");
  if (!latest_link.empty()) {
    fs::remove(latest_link, ec);
    fs::create_directory_symlink(fs::absolute(dir), latest_link, ec);  // best effort
  }
}

std::string RunFolder::FigurePath(const std::string& name) const {
  return (fs::path(dir_) / "figures" / name).string();
}

std::string RunFolder::ModelPath(const std::string& name) const {
  std::error_code ec;
  fs::create_directories(fs::path(dir_) / "model", ec);
  if (ec) throw std::runtime_error(dir_ + "/model: cannot create: " + ec.message());
  return (fs::path(dir_) / "model" / name).string();
}

std::string RunFolder::ScanPath(int scan_id) const {
  char name[64];
  std::snprintf(name, sizeof(name), "scan_%06d.pcd", scan_id);
  return (fs::path(dir_) / "scans" / name).string();
}

void RunFolder::WriteScan(const Scan& scan) {
  const std::string path = ScanPath(scan.id);
  // The project's own writer: VIEWPOINT to 17 digits, empty clouds too, atomic.
  WritePcd(path, scan.points_sensor ? *scan.points_sensor : Cloud(), scan.T_world_sensor,
           PcdDataFormat::kBinary);
  poses_ << KittiPoseLine(scan.T_world_sensor) << "\n";
  poses_.flush();
  if (!poses_) {
    poses_.clear();
    throw std::runtime_error((fs::path(dir_) / "scans" / "poses.txt").string() +
                             ": write failed: " + std::strerror(errno));
  }
}

void RunFolder::AppendDecision(const Decision& d, const Pose2& robot, const std::string& outcome) {
  json j;
  j["scan"] = d.scan_id;
  j["pose"] = PoseJson(robot);
  j["mode"] = ToString(d.mode);
  j["decision"] = ToString(d.kind);
  j["outcome"] = outcome;
  j["explored_area_m2"] = d.explored_area_m2;
  j["k1"] = d.nbv2d.k1;
  j["k2"] = d.nbv2d.k2;
  json jumps = json::array();
  for (const JumpEdge& e : d.jump_edges) jumps.push_back({{"a", XyJson(e.seg.a)}, {"b", XyJson(e.seg.b)}, {"length_m", e.length_m()}});
  j["jump_edges"] = jumps;
  json cands = json::array();
  for (const Candidate& c : d.nbv2d.candidates) {
    json cj = {{"position", XyJson(c.position_world)},
               {"jump_edge", c.jump_edge},
               {"status", ToString(c.status)}};
    if (c.visible_unknown_m2 >= 0.0) cj["visible_unknown_m2"] = c.visible_unknown_m2;
    if (c.status == Candidate::Status::kOk) {
      cj["path_m"] = c.path_m;
      if (!c.path_exact) cj["path_is_lower_bound"] = true;
      cj["distance_term"] = c.distance_term;
      cj["angle_term"] = c.angle_term;
      cj["score"] = c.score;
    }
    cands.push_back(cj);
  }
  j["candidates"] = cands;
  j["chosen"] = d.nbv2d.best;
  if (d.kind == Decision::Kind::kGoal) j["goal"] = PoseJson(d.goal);
  else j["goal"] = nullptr;
  json new_rooms = json::array();
  for (const Room& room : d.new_rooms) new_rooms.push_back(room.id);
  j["new_rooms"] = new_rooms;
  j["planner"] = ToString(d.planner);
  j["room"] = d.room;
  j["rooms_done"] = d.rooms_done;
  if (d.has_nbv3d) {
    // The paper's Table 1: unseen (U), potential positions (PP), potentially seen (PS).
    const Nbv3dResult& r = d.nbv3d;
    json n = {{"U", r.unseen},
              {"PP", r.potential_positions},
              {"PS", r.potential_seen},
              {"frontier", r.frontier},
              {"undersampled", r.undersampled},
              {"surface", r.surface},
              {"rejected_collision", r.rejected_collision},
              {"rejected_unreachable", r.rejected_unreachable},
              {"room_done", r.room_done},
              {"outcome", ToString(r.outcome)},
              {"best_visible", r.best_visible}};
    if (r.best >= 0) {
      const Candidate3d& b = r.candidates[r.best];
      n["best"] = {{"position", {b.sensor_world.x(), b.sensor_world.y(), b.sensor_world.z()}},
                   {"yaw_rad", b.yaw_rad},
                   {"visible", b.visible},
                   {"path_m", b.path_m}};
    }
    j["nbv3d"] = n;
  }
  if (d.registration.status != RegisterResult::Status::kDisabled) {
    const RegisterResult& g = d.registration;
    const Eigen::Vector3d t = g.T_world_sensor.translation();
    j["registration"] = {
        {"status", ToString(g.status)},
        {"overlap", g.overlap},
        {"rmse_m", g.rmse_m},
        {"median_distance_seed_m", g.median_distance_seed_m},
        {"median_distance_m", g.median_distance_m},
        {"correction_m", g.correction_m},
        {"correction_deg", g.correction_rad * 180.0 / kPi},
        {"map_points", g.map_points},
        {"position_used", {t.x(), t.y(), t.z()}},
        {"position_seed",
         {g.T_world_seed.translation().x(), g.T_world_seed.translation().y(),
          g.T_world_seed.translation().z()}},
        {"yaw_seed_rad", RobotPoseOf(g.T_world_seed).yaw_rad},
        {"yaw_used_rad", RobotPoseOf(g.T_world_sensor).yaw_rad}};
  }
  j["times_ms"] = d.times_ms;
  if (!d.note.empty()) j["note"] = d.note;
  decisions_ << j.dump() << "\n";
  decisions_.flush();
  if (!decisions_) {
    decisions_.clear();
    throw std::runtime_error((fs::path(dir_) / "decisions.jsonl").string() +
                             ": write failed: " + std::strerror(errno));
  }
}

void RunFolder::WriteReport(const RunReport& r) const {
  json j;
  j["status"] = r.status;
  j["mode"] = r.mode;
  j["world"] = r.world;
  j["sensor"] = r.sensor;
  j["scans"] = r.scans;
  j["path_length_m"] = r.path_length_m;
  j["explored_area_m2"] = r.explored_area_m2;
  if (r.explored_outside_rooms_m2 >= 0) j["explored_outside_rooms_m2"] = r.explored_outside_rooms_m2;
  j["reachable_free_area_m2"] = r.reachable_free_area_m2;
  j["connected_free_area_m2"] = r.connected_free_area_m2;
  j["explored_fraction"] =
      r.reachable_free_area_m2 > 0 ? r.explored_area_m2 / r.reachable_free_area_m2 : 0.0;
  j["unreachable_goals"] = r.unreachable_goals;
  j["jump_edges_left"] = r.jump_edges_left;
  j["frontiers_unreached"] = r.frontiers_unreached;
  json left = json::array();
  for (const RunReport::FrontierLeft& f : r.frontiers_left)
    left.push_back({{"candidate", {f.candidate_world.x(), f.candidate_world.y()}}, {"why", f.why}});
  j["frontiers_left"] = left;
  json given_up = json::array();
  for (const GivenUpGoal& g : r.goals_given_up)
    given_up.push_back(
        {{"goal", {g.goal_world.x(), g.goal_world.y()}}, {"scan", g.scan_id}, {"why", g.why}});
  j["goals_given_up"] = given_up;
  j["wall_time_s"] = r.wall_time_s;
  json timing = json::object();
  for (const auto& [stage, s] : SummarizeTimes(r.times_per_scan))
    timing[stage] = {{"median", s.median_ms}, {"p95", s.p95_ms}, {"max", s.max_ms}, {"samples", s.samples}};
  j["timing_ms"] = timing;
  json rooms = json::array();
  for (const Room& room : r.rooms) {
    json verts = json::array();
    for (const Vec2& v : room.polygon) verts.push_back(XyJson(v));
    rooms.push_back({{"id", room.id},
                     {"vertices", verts},
                     {"area_m2", room.area_m2},
                     {"detected_at_scan", room.detected_at_scan},
                     {"found_by", ToString(room.source)},
                     {"bbox_min", XyJson(room.bbox.min())},
                     {"bbox_max", XyJson(room.bbox.max())},
                     {"cuboid_height_m", room.cuboid.max().z()}});
    if (room.merged_into >= 0) rooms.back()["merged_into"] = room.merged_into;
  }
  j["rooms"] = rooms;
  json progress = json::array();
  for (std::size_t i = 0; i < r.room_progress.size(); ++i) {
    const RoomProgress& p = r.room_progress[i];
    progress.push_back({{"id", static_cast<int>(i)},
                        {"status", ToString(p.status)},
                        {"scans_3d", p.scans_3d},
                        {"replans_3d", p.replans_3d},
                        {"scans_integrated", p.scans_integrated},
                        {"unseen_at_start", p.unseen_at_start},
                        {"unseen_at_end", p.unseen_at_end},
                        {"potential_seen_at_end", p.potential_seen_at_end},
                        {"best_visible_at_end", p.best_visible_at_end},
                        {"undersampled_at_end", p.undersampled_at_end},
                        {"surface_at_end", p.surface_at_end},
                        {"model_bytes", p.model_bytes},
                        {"closed_because", ToString(p.closed_because)}});
  }
  j["room_3d"] = progress;
  json refused = json::array();
  for (const RunReport::RefusedScan& rs : r.refused_scans)
    refused.push_back({{"scan", rs.id}, {"reason", rs.reason}});
  j["refused_scans"] = refused;
  j["far_points_dropped"] = r.far_points_dropped;
  if (r.room_score.detected_rooms >= 0)
    j["room_score"] = {{"precision_room_mean", r.room_score.precision_room_mean},
                       {"recall_room_mean", r.room_score.recall_room_mean},
                       {"mean_iou", r.room_score.mean_iou},
                       {"detected_rooms", r.room_score.detected_rooms},
                       {"true_rooms", r.room_score.true_rooms}};
  if (!r.registration_status.empty()) {
    std::vector<double> seed, used;
    for (const auto& [a, b] : r.registration_distances_m) {
      seed.push_back(a);
      used.push_back(b);
    }
    j["registration"] = {{"scans", r.registration_status},
                         {"median_distance_to_map_m",
                          {{"at_reported_pose", Quantile(seed, 0.5)},
                           {"at_pose_used", Quantile(used, 0.5)},
                           {"scans", seed.size()}}}};
  }
  if (!r.pose_errors.empty()) {
    json errors = json::object();
    for (const auto& [name, e] : r.pose_errors)
      errors[name] = {{"poses", e.poses},
                      {"rmse_m", e.rmse_m},
                      {"max_m", e.max_m},
                      {"rmse_yaw_deg", e.rmse_yaw_deg},
                      {"max_yaw_deg", e.max_yaw_deg},
                      {"rmse_rot_deg", e.rmse_rot_deg},
                      {"max_rot_deg", e.max_rot_deg}};
    j["pose_error"] = errors;
    j["pose_reference"] = r.pose_reference;
  }
  j["write_errors"] = r.write_errors;
  j["scans_3d"] = r.scans_3d;
  j["peak_rss_mb"] = r.peak_rss_mb;
  j["peak_rss_exploration_mb"] = r.peak_rss_exploration_mb;
  j["voxel_model_peak_bytes"] = r.voxel_model_peak_bytes;
  j["dense_points"] = r.dense_points;
  j["dense_model_bytes"] = r.dense_model_bytes;
  j["memory_peak_bytes"] = r.memory_peak_bytes;
  j["dense_tiles"] = {{"spilled", r.dense_tiles_spilled}, {"appended", r.dense_tiles_appended}, {"compacted", r.dense_tiles_compacted}};
  j["dense_points_saturated"] = r.dense_points_saturated;
  double total_ms = 0.0;
  std::vector<double> per_scan;
  for (const StageTimes& t : r.times_per_scan) {
    double s = 0.0;
    for (const auto& kv : t) s += kv.second;
    per_scan.push_back(s);
    total_ms += s;
  }
  std::sort(per_scan.begin(), per_scan.end());
  j["time_per_scan_ms"] = {{"median", per_scan.empty() ? 0.0 : per_scan[per_scan.size() / 2]},
                           {"mean", per_scan.empty() ? 0.0 : total_ms / per_scan.size()}};
  if (r.coverage >= 0.0) {
    auto curve = [](const std::vector<std::pair<double, double>>& c) {
      json a = json::array();
      for (const auto& [t, v] : c) a.push_back({{"tolerance_m", t}, {"coverage", v}});
      return a;
    };
    j["coverage"] = r.coverage;
    j["coverage_oracle"] = r.coverage_oracle >= 0 ? json(r.coverage_oracle) : json(nullptr);
    j["coverage_of_oracle"] =
        r.coverage_oracle > 0 ? json(r.coverage / r.coverage_oracle) : json(nullptr);
    j["coverage_tolerance_m"] = r.coverage_tolerance_m;
    j["coverage_samples"] = r.coverage_samples;
    j["oracle_positions"] = r.oracle_positions;
    j["coverage_curve"] = curve(r.coverage_curve);
    j["coverage_oracle_curve"] = curve(r.coverage_oracle_curve);
    json by_room = json::array();
    for (const RunReport::RoomCoverage& c : r.coverage_by_room)
      by_room.push_back({{"room", c.name},
                         {"samples", c.samples},
                         {"coverage", c.coverage},
                         {"coverage_of_oracle", c.of_oracle >= 0 ? json(c.of_oracle) : json(nullptr)}});
    j["coverage_by_room"] = by_room;
  }
  j["files"] = r.files;
  WriteFileAtomic((fs::path(dir_) / "report.json").string(), j.dump(2) + "\n");
}

}  // namespace roomex::io

#include "io/run_folder.h"

#include <pcl/io/pcd_io.h>

#include <algorithm>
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

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}
}  // namespace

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

void WriteFileAtomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw std::runtime_error(path + ": cannot open for writing");
    const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size() &&
                    std::fflush(f) == 0;
    std::fclose(f);
    if (!ok) throw std::runtime_error(path + ": write failed");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw std::runtime_error(path + ": rename failed: " + ec.message());
}

std::string KittiPoseLine(const Eigen::Isometry3d& T) {
  std::ostringstream os;
  os << std::setprecision(9);
  const Eigen::Matrix<double, 3, 4> m = T.matrix().topRows<3>();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) os << (r || c ? " " : "") << m(r, c);
  return os.str();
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

void RunFolder::WriteScan(const Scan& scan) {
  char name[64];
  std::snprintf(name, sizeof(name), "scan_%06d.pcd", scan.id);
  Cloud cloud = scan.points_sensor ? *scan.points_sensor : Cloud();
  cloud.width = static_cast<std::uint32_t>(cloud.size());
  cloud.height = 1;
  const Eigen::Vector3d t = scan.T_world_sensor.translation();
  cloud.sensor_origin_ = Eigen::Vector4f(t.x(), t.y(), t.z(), 0.0f);
  cloud.sensor_orientation_ = Eigen::Quaternionf(scan.T_world_sensor.rotation().cast<float>());
  const std::string path = (fs::path(dir_) / "scans" / name).string();
  if (cloud.empty()) {
    // PCL refuses to write an empty cloud; write the header by hand so that the
    // sequence keeps one file per scan.
    std::ostringstream os;
    os << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\n"
          "TYPE F F F\nCOUNT 1 1 1\nWIDTH 0\nHEIGHT 1\nVIEWPOINT "
       << t.x() << " " << t.y() << " " << t.z() << " " << cloud.sensor_orientation_.w() << " "
       << cloud.sensor_orientation_.x() << " " << cloud.sensor_orientation_.y() << " "
       << cloud.sensor_orientation_.z() << "\nPOINTS 0\nDATA binary\n";
    WriteFileAtomic(path, os.str());
  } else if (pcl::io::savePCDFileBinary(path, cloud) != 0) {
    throw std::runtime_error(path + ": cannot write the scan");
  }
  poses_ << KittiPoseLine(scan.T_world_sensor) << "\n";
  poses_.flush();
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
    if (c.status == Candidate::Status::kOk) {
      cj["path_m"] = c.path_m;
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
  j["times_ms"] = d.times_ms;
  if (!d.note.empty()) j["note"] = d.note;
  decisions_ << j.dump() << "\n";
  decisions_.flush();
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
  j["reachable_free_area_m2"] = r.reachable_free_area_m2;
  j["explored_fraction"] =
      r.reachable_free_area_m2 > 0 ? r.explored_area_m2 / r.reachable_free_area_m2 : 0.0;
  j["unreachable_goals"] = r.unreachable_goals;
  j["jump_edges_left"] = r.jump_edges_left;
  j["frontiers_unreached"] = r.frontiers_unreached;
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
                     {"bbox_min", XyJson(room.bbox.min())},
                     {"bbox_max", XyJson(room.bbox.max())},
                     {"cuboid_height_m", room.cuboid.max().z()}});
  }
  j["rooms"] = rooms;
  WriteFileAtomic((fs::path(dir_) / "report.json").string(), j.dump(2) + "\n");
}

}  // namespace roomex::io

#include "apps/bench_rooms.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <streambuf>
#include <string>
#include <vector>

#include "apps/explore.h"
#include "apps/flags.h"
#include "io/report/run_folder.h"
#include "sim/room_score.h"
#include "sim/world.h"

namespace roomex::app {
namespace fs = std::filesystem;
namespace {

using Json = nlohmann::ordered_json;

constexpr int kMinGtPixels = 100;  // ground-truth regions of this many pixels or fewer are dropped
constexpr int kFreeThreshold = 250;  // pixels above this are free (map and ground truth)
constexpr const char* kGtSuffix = "_gt_segmentation";
constexpr const char* kFurnituresSuffix = "_furnitures";

struct BenchArgs {
  std::string dir;
  std::string out;
  std::string config = "configs/default.yaml";
  bool config_given = false;
  std::optional<int> max_scans;
  std::string only;
  bool furnitures = true;
  bool keep_runs = false;
  bool quiet = false;
  unsigned start_seed = 0;  // 0: each map's own start; else a random start per map
};

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Forwards to `out`, starting every line with `prefix` (the exploration's progress lines
// nested under the benchmark's).
class PrefixBuf : public std::streambuf {
 public:
  PrefixBuf(std::ostream& out, std::string prefix) : out_(out), prefix_(std::move(prefix)) {}

 protected:
  int overflow(int ch) override {
    if (ch == traits_type::eof()) return traits_type::not_eof(ch);
    if (at_line_start_) out_ << prefix_;
    out_.put(static_cast<char>(ch));
    at_line_start_ = ch == '\n';
    if (at_line_start_) out_.flush();
    return ch;
  }
  int sync() override {
    out_.flush();
    return 0;
  }

 private:
  std::ostream& out_;
  std::string prefix_;
  bool at_line_start_ = true;
};

struct MapJob {
  std::string name;     // NAME
  std::string variant;  // "plain" or "furnitures"
  fs::path map_png;     // the world
  fs::path plain_png;   // NAME.png: its free pixels are where areas are counted
  fs::path gt_png;      // NAME_gt_segmentation.png
  std::string Key() const { return variant == "plain" ? name : name + kFurnituresSuffix; }
};

std::vector<MapJob> FindMaps(const BenchArgs& a) {
  std::error_code ec;
  if (!fs::is_directory(a.dir, ec)) throw std::runtime_error(a.dir + ": not a directory");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(a.dir, ec)) {
    const fs::path p = e.path();
    if (p.extension() != ".png") continue;
    const std::string stem = p.stem().string();
    if (EndsWith(stem, kGtSuffix) || EndsWith(stem, kFurnituresSuffix)) continue;
    if (!fs::is_regular_file(fs::path(a.dir) / (stem + kGtSuffix + ".png"), ec)) continue;
    names.push_back(stem);
  }
  if (ec) throw std::runtime_error(a.dir + ": cannot list the directory: " + ec.message());
  std::sort(names.begin(), names.end());
  if (!a.only.empty()) {
    const bool found = std::find(names.begin(), names.end(), a.only) != names.end();
    names.assign(found ? 1 : 0, a.only);
    if (!found)
      throw std::runtime_error((fs::path(a.dir) / (a.only + ".png")).string() +
                               ": no such map with a " + kGtSuffix + ".png beside it");
  }
  if (names.empty())
    throw std::runtime_error(a.dir + ": no NAME.png with a NAME" + kGtSuffix + ".png beside it");
  std::vector<MapJob> jobs;
  for (const std::string& n : names) {
    MapJob j;
    j.name = n;
    j.variant = "plain";
    j.plain_png = j.map_png = fs::path(a.dir) / (n + ".png");
    j.gt_png = fs::path(a.dir) / (n + kGtSuffix + ".png");
    jobs.push_back(j);
    const fs::path furn = fs::path(a.dir) / (n + kFurnituresSuffix + ".png");
    if (a.furnitures && fs::is_regular_file(furn, ec)) {
      j.variant = "furnitures";
      j.map_png = furn;
      jobs.push_back(j);
    }
  }
  return jobs;
}

struct Row {
  MapJob job;
  std::string status;  // the exploration's status, or "error"
  std::string error;
  int scans = 0;
  double time_s = 0.0;
  double explored_fraction = 0.0;   // explored / reachable free area
  std::vector<double> rooms_ms;     // room detection's time, one per scan
  sim::SegmentationScore score;
  // Recall over the true rooms the robot could enter at all (RoomsConnectedToStart).
  sim::RecallOver reachable;
  Json json;
};

const char* kScoreKeys[] = {"precision_room_mean", "precision_pixel", "recall_room_mean",
                            "recall_pixel", "mean_iou"};

std::vector<double> ScoreValues(const sim::SegmentationScore& s) {
  return {s.precision_room_mean, s.precision_pixel, s.recall_room_mean, s.recall_pixel, s.mean_iou};
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, std::floor(q * (v.size() - 1) + 0.5)))];
}

std::string Fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

// Explores one map and scores it; throws on a bad file.
void RunOne(const BenchArgs& a, const std::string& config, const fs::path& figures_dir,
            const fs::path& runs_dir, Row* row) {
  const MapJob& job = row->job;
  const auto t0 = std::chrono::steady_clock::now();
  const sim::FloorPlanOptions floor_plan = [&] {
    sim::FloorPlanOptions o;
    o.free_threshold = kFreeThreshold;
    o.furniture_blobs = job.variant == "furnitures";
    if (a.start_seed != 0) {
      // One start per map and seed, the same on every machine (FNV-1a of the map's key).
      std::uint32_t h = 2166136261u ^ a.start_seed;
      for (const char ch : job.Key()) h = (h ^ static_cast<unsigned char>(ch)) * 16777619u;
      o.random_start_seed = h == 0 ? 1 : h;
    }
    return o;
  }();
  const double res = floor_plan.resolution_m;
  const sim::GrayImage plain = sim::ReadGrayPng(job.plain_png.string());
  const sim::GrayImage shown =
      job.map_png == job.plain_png ? plain : sim::ReadGrayPng(job.map_png.string());
  const sim::LabelImage truth = sim::GroundTruthRooms(job.gt_png.string(), kMinGtPixels);
  auto same_size = [&](const fs::path& p, int w, int h) {
    if (w != plain.width || h != plain.height)
      throw std::runtime_error(p.string() + ": image is " + std::to_string(w) + " x " +
                               std::to_string(h) + ", but " + job.plain_png.string() + " is " +
                               std::to_string(plain.width) + " x " + std::to_string(plain.height));
  };
  same_size(job.gt_png, truth.width, truth.height);
  same_size(job.map_png, shown.width, shown.height);
  const std::vector<std::uint8_t> free_mask = sim::FreeMask(plain, kFreeThreshold);

  ExploreArgs ea;
  ea.world_path = job.map_png.string();
  ea.config_path = config;
  ea.mode = ExploreMode::kRooms;
  ea.max_scans = a.max_scans;
  ea.figure_per_scan = false;
  ea.score_coverage = false;  // this bench scores rooms, not surfaces
  ea.rooms_in_3d = false;     // detection alone, as the paper tests it (section 3)
  ea.export_models = false;
  ea.quiet = a.quiet;
  ea.floor_plan = floor_plan;
  const bool temp_run = runs_dir.empty();
  ea.out_dir =
      (temp_run ? fs::temp_directory_path() /
                      ("roomex_bench_rooms_" + std::to_string(::getpid()) + "_" + job.Key())
                : runs_dir / job.Key())
          .string();
  ea.force = true;  // the benchmark's own run folders: an earlier run's is replaced
  std::error_code ec;
  if (temp_run) fs::remove_all(ea.out_dir, ec);
  ExploreOutcome outcome;
  {
    PrefixBuf buf(std::cout, "    ");
    std::ostream progress(&buf);
    try {
      outcome = RunSimulatedExploration(ea, progress);
    } catch (...) {
      progress.flush();
      if (temp_run) fs::remove_all(ea.out_dir, ec);
      throw;
    }
    progress.flush();
  }
  if (temp_run) fs::remove_all(ea.out_dir, ec);
  const io::RunReport& report = outcome.report;

  // The rooms as they ended: one merged from pieces counts once (the pieces it took in
  // keep their record, naming it).
  std::vector<Ring2> polygons;
  std::vector<std::size_t> room_of_label;  // label - 1 -> index into report.rooms
  for (std::size_t i = 0; i < report.rooms.size(); ++i)
    if (report.rooms[i].merged_into < 0) {
      polygons.push_back(report.rooms[i].polygon);
      room_of_label.push_back(i);
    }
  const sim::LabelImage detected = sim::RasterizeRooms(polygons, plain.width, plain.height, res);
  row->score = sim::Score(detected, truth, free_mask);
  const std::vector<char> reachable = sim::RoomsConnectedToStart(
      truth, free_mask, plain.height - 1 - static_cast<int>(std::floor(outcome.world_start.y_m / res)),
      static_cast<int>(std::floor(outcome.world_start.x_m / res)));
  row->reachable = sim::MeanRecallOver(row->score, reachable);
  row->status = report.status;
  row->scans = report.scans;
  row->explored_fraction = report.reachable_free_area_m2 > 0
                               ? report.explored_area_m2 / report.reachable_free_area_m2
                               : 0.0;
  for (const StageTimes& t : report.times_per_scan)
    if (const auto it = t.find("rooms"); it != t.end()) row->rooms_ms.push_back(it->second);
  const sim::SegmentationScore& s = row->score;

  const fs::path figure = figures_dir / (job.Key() + ".png");
  std::ostringstream l1, l2;
  l1 << job.Key() << " (" << job.variant << "): " << report.scans << " scans, " << report.status
     << ", detected " << s.detected_rooms << " / true " << s.gt_rooms << " rooms";
  l2 << "P_room " << Fmt("%.3f", s.precision_room_mean) << "  P_pix "
     << Fmt("%.3f", s.precision_pixel) << "  R_room " << Fmt("%.3f", s.recall_room_mean)
     << "  R_pix " << Fmt("%.3f", s.recall_pixel) << "  IoU " << Fmt("%.3f", s.mean_iou);
  sim::WriteRoomsPicture(
      figure.string(), shown, truth, detected, polygons, res,
      {l1.str(), l2.str(), "true rooms: pastel, tN = truth label N; detected: outline + fill, numbered in order"});
  row->time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const double px_m2 = res * res;
  Json& j = row->json;
  j["explored_area_m2"] = report.explored_area_m2;
  j["explored_fraction"] = row->explored_fraction;
  j["rooms_ms_median"] = Quantile(row->rooms_ms, 0.5);
  j["rooms_ms_p95"] = Quantile(row->rooms_ms, 0.95);
  j["reachable_free_area_m2"] = report.reachable_free_area_m2;
  j["explored_outside_rooms_m2"] = report.explored_outside_rooms_m2;  // in no room at the end
  j["path_length_m"] = report.path_length_m;
  j["start_xy_m"] = {outcome.world_start.x_m, outcome.world_start.y_m};
  j["figure"] = figure.string();
  if (!temp_run) j["run_dir"] = ea.out_dir;
  Json det = Json::array();
  for (const sim::RoomMatch& m : s.detected) {
    const Room& r = report.rooms[room_of_label[static_cast<std::size_t>(m.label - 1)]];
    det.push_back({{"label", m.label},
                   {"id", r.id},
                   {"detected_at_scan", r.detected_at_scan},
                   {"found_by", ToString(r.source)},
                   {"polygon_area_m2", r.area_m2},
                   {"free_area_m2", m.area_px * px_m2},
                   {"gt_match", m.match},
                   {"overlap_m2", m.overlap_px * px_m2},
                   {"precision", m.ratio}});
  }
  Json gt = Json::array();
  for (const sim::RoomMatch& m : s.truth) {
    gt.push_back({{"label", m.label},
                  {"area_m2", m.area_px * px_m2},
                  {"detected_match", m.match},
                  {"overlap_m2", m.overlap_px * px_m2},
                  {"recall", m.ratio},
                  {"iou", m.iou},
                  {"reachable", reachable[static_cast<std::size_t>(m.label)] != 0}});
  }
  j["detected"] = det;
  j["truth"] = gt;
}

Json RowJson(const Row& r) {
  Json j;
  j["name"] = r.job.name;
  j["variant"] = r.job.variant;
  j["map"] = r.job.map_png.string();
  j["ground_truth"] = r.job.gt_png.string();
  j["status"] = r.status;
  if (!r.error.empty()) j["error"] = r.error;
  j["scans"] = r.scans;
  j["time_s"] = r.time_s;
  j["detected_rooms"] = r.score.detected_rooms;
  j["gt_rooms"] = r.score.gt_rooms;
  const std::vector<double> v = ScoreValues(r.score);
  for (std::size_t k = 0; k < v.size(); ++k) j[kScoreKeys[k]] = v[k];
  j["gt_rooms_reachable"] = r.reachable.rooms;
  j["recall_room_mean_reachable"] = r.reachable.recall_room_mean;
  for (const auto& [k, val] : r.json.items()) j[k] = val;
  return j;
}

// Means over the rows that ran (not "error") and pass `keep`.
template <typename Keep>
Json MeanJson(const std::vector<Row>& rows, const std::string& name, Keep keep) {
  std::vector<double> sum(std::size(kScoreKeys), 0.0);
  int n = 0, det = 0, gt = 0, gt_reachable = 0, scans = 0;
  double time_s = 0.0, explored = 0.0, recall_reachable = 0.0;
  std::vector<double> rooms_ms;
  for (const Row& r : rows) {
    if (r.status == "error" || !keep(r)) continue;
    explored += r.explored_fraction;
    rooms_ms.insert(rooms_ms.end(), r.rooms_ms.begin(), r.rooms_ms.end());
    const std::vector<double> v = ScoreValues(r.score);
    for (std::size_t k = 0; k < v.size(); ++k) sum[k] += v[k];
    det += r.score.detected_rooms;
    gt += r.score.gt_rooms;
    gt_reachable += r.reachable.rooms;
    recall_reachable += r.reachable.recall_room_mean;
    scans += r.scans;
    time_s += r.time_s;
    ++n;
  }
  Json j;
  j["name"] = name;
  j["maps"] = n;
  for (std::size_t k = 0; k < sum.size(); ++k) j[kScoreKeys[k]] = n ? sum[k] / n : 0.0;
  j["detected_rooms_total"] = det;
  j["gt_rooms_total"] = gt;
  j["gt_rooms_reachable_total"] = gt_reachable;
  j["recall_room_mean_reachable"] = n ? recall_reachable / n : 0.0;  // mean of the maps' means
  j["scans_mean"] = n ? static_cast<double>(scans) / n : 0.0;
  j["time_s_total"] = time_s;
  j["explored_fraction"] = n ? explored / n : 0.0;
  j["rooms_ms_median"] = Quantile(rooms_ms, 0.5);  // over every scan of these maps
  j["rooms_ms_p95"] = Quantile(rooms_ms, 0.95);
  return j;
}

std::string TableHeader() {
  char buf[220];
  std::snprintf(buf, sizeof(buf),
                "%-22s %-10s %5s %-9s %6s %4s %4s %7s %7s %7s %7s %7s %7s %9s %8s", "map",
                "variant", "scans", "status", "expl%", "det", "gt", "P_room", "P_pix", "R_room",
                "R_reach", "R_pix", "IoU", "rooms_ms", "time_s");
  return buf;
}

std::string TableRow(const Row& r) {
  char buf[240];
  const sim::SegmentationScore& s = r.score;
  const std::string rooms_ms = Fmt("%.0f", Quantile(r.rooms_ms, 0.5)) + "/" +
                               Fmt("%.0f", Quantile(r.rooms_ms, 0.95));
  std::snprintf(buf, sizeof(buf),
                "%-22s %-10s %5d %-9s %6.1f %4d %4d %7.3f %7.3f %7.3f %7.3f %7.3f %7.3f %9s %8.1f",
                r.job.name.c_str(), r.job.variant.c_str(), r.scans, r.status.c_str(),
                100.0 * r.explored_fraction, s.detected_rooms, s.gt_rooms,
                s.precision_room_mean, s.precision_pixel, s.recall_room_mean,
                r.reachable.recall_room_mean, s.recall_pixel, s.mean_iou, rooms_ms.c_str(),
                r.time_s);
  return buf;
}

std::string MeanRow(const Json& m, const std::string& variant) {
  char buf[240];
  const std::string rooms_ms = Fmt("%.0f", m["rooms_ms_median"].get<double>()) + "/" +
                               Fmt("%.0f", m["rooms_ms_p95"].get<double>());
  std::snprintf(buf, sizeof(buf),
                "%-22s %-10s %5.0f %-9s %6.1f %4d %4d %7.3f %7.3f %7.3f %7.3f %7.3f %7.3f %9s %8.1f",
                ("mean (" + std::to_string(m["maps"].get<int>()) + " maps)").c_str(),
                variant.c_str(), m["scans_mean"].get<double>(), "",
                100.0 * m["explored_fraction"].get<double>(),
                m["detected_rooms_total"].get<int>(), m["gt_rooms_total"].get<int>(),
                m["precision_room_mean"].get<double>(), m["precision_pixel"].get<double>(),
                m["recall_room_mean"].get<double>(), m["recall_room_mean_reachable"].get<double>(),
                m["recall_pixel"].get<double>(),
                m["mean_iou"].get<double>(), rooms_ms.c_str(), m["time_s_total"].get<double>());
  return buf;
}

int Run(const BenchArgs& a) {
  const std::vector<MapJob> jobs = FindMaps(a);
  std::string config = Resolve(a.config);
  if (!fs::exists(config)) {
    if (a.config_given) throw std::runtime_error(a.config + ": config file does not exist");
    config.clear();  // code defaults
  }
  const fs::path out(a.out);
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  const fs::path base = out.parent_path() / out.stem();
  const fs::path figures_dir = base.string() + "_figures";
  fs::create_directories(figures_dir);
  const fs::path runs_dir = a.keep_runs ? fs::path(base.string() + "_runs") : fs::path();
  if (!runs_dir.empty()) fs::create_directories(runs_dir);

  std::cout << "roomex bench rooms: " << jobs.size() << " maps from " << a.dir << ", config "
            << (config.empty() ? std::string("(code defaults)") : config) << "\n"
            << std::flush;
  std::vector<Row> rows;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    Row row;
    row.job = jobs[i];
    std::cout << "[" << i + 1 << "/" << jobs.size() << "] " << row.job.name << " ("
              << row.job.variant << "): exploring " << row.job.map_png.string() << "\n"
              << std::flush;
    const auto t_map = std::chrono::steady_clock::now();
    try {
      RunOne(a, config, figures_dir, runs_dir, &row);
    } catch (const std::exception& e) {
      row.status = "error";
      row.error = e.what();
      row.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_map).count();
      std::cerr << "roomex bench rooms: " << row.job.Key() << ": error: " << e.what() << "\n";
    }
    if (row.status != "error") std::cout << "  " << TableRow(row) << "\n" << std::flush;
    rows.push_back(std::move(row));
  }

  Json j;
  j["benchmark"] = "rooms";
  j["dir"] = a.dir;
  j["config"] = config;
  if (a.max_scans) j["max_scans"] = *a.max_scans;
  if (a.start_seed) j["start_seed"] = a.start_seed;
  j["scoring"] =
      "Bormann et al. 2016 / ROSE2: each detected room is matched to the ground-truth room it "
      "overlaps most (precision = overlap / detected area), each ground-truth room to the "
      "detected room it overlaps most (recall = overlap / true area, IoU with that room); "
      "room means and pixel-pooled sums; pixels counted only where the plain map is free "
      "(> 250); ground-truth regions of <= 100 px dropped. recall_room_mean_reachable: the same "
      "recall averaged only over the ground-truth rooms with a free pixel 4-connected to the "
      "robot's start through free pixels (rooms no robot could enter, such as scan wedges "
      "outside the walls, left out); recall_room_mean counts every room";
  j["min_gt_pixels"] = kMinGtPixels;
  Json maps = Json::array();
  for (const Row& r : rows) maps.push_back(RowJson(r));
  j["maps"] = maps;
  j["mean"] = MeanJson(rows, "mean", [](const Row&) { return true; });
  Json by_variant;
  for (const char* v : {"plain", "furnitures"}) {
    const std::string variant = v;
    const Json m = MeanJson(rows, "mean", [&](const Row& r) { return r.job.variant == variant; });
    if (m["maps"].get<int>() > 0) by_variant[variant] = m;
  }
  j["mean_by_variant"] = by_variant;
  io::WriteFileAtomic(out.string(), j.dump(2) + "\n");

  std::cout << "\n" << TableHeader() << "\n";
  int errors = 0;
  for (const Row& r : rows) {
    if (r.status == "error") {
      ++errors;
      std::cout << r.job.name << " " << r.job.variant << ": error: " << r.error << "\n";
    } else {
      std::cout << TableRow(r) << "\n";
    }
  }
  for (const auto& [variant, m] : by_variant.items()) std::cout << MeanRow(m, variant) << "\n";
  if (by_variant.size() > 1) std::cout << MeanRow(j["mean"], "all") << "\n";
  // Published figures on the 20 IPA maps (offline, on the complete map), for comparison:
  std::cout << "R_reach: recall over the true rooms connected to the start (any gap width)\n"
               "published (offline, complete maps; room means P / R):\n"
               "  ROSE2 (Luperto et al. 2022)     plain 0.933 / 0.976   furnished 0.935 / 0.910\n"
               "  Voronoi (Bormann et al. 2016)   plain 0.948 / 0.950   furnished 0.945 / 0.866\n";
  std::cout << "\nresults: " << out.string() << "\nfigures: " << figures_dir.string() << "/\n"
            << "total "
            << Fmt("%.0f",
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count())
            << " s\n";
  if (errors) {
    std::cerr << "roomex bench rooms: " << errors << " of " << rows.size() << " maps failed\n";
    return 1;
  }
  return 0;
}

}  // namespace

int BenchRooms(int argc, char** argv) {
  BenchArgs a;
  FlagReader f("bench rooms",
               "For every map NAME.png in DIR with a NAME_gt_segmentation.png beside it (and "
               "its NAME_furnitures.png variant, scored against the same ground truth): "
               "explore it in simulation with room detection on and score the detected rooms "
               "against the ground truth (precision and recall as room means and "
               "pixel-pooled, mean IoU).");
  f.Positional("DIR", "the folder of floor plans and their ground truth", &a.dir)
      .String("--out", "FILE.json", "the results; pictures go to <FILE stem>_figures/", &a.out)
      .Required()
      .Value("--config", "PATH", "pipeline config (default configs/default.yaml)",
             [&](const std::string& v) {
               a.config = v;
               a.config_given = true;
             })
      .Int("--max-scans", "N", "stop each exploration after N scans (default: the config's)", 1,
           100000, &a.max_scans)
      .String("--only", "NAME", "run only the map NAME (both variants)", &a.only)
      .Switch("--no-furnitures", "skip the _furnitures variants", &a.furnitures, false)
      .Switch("--keep-runs", "keep each exploration's run folder in <FILE stem>_runs/",
              &a.keep_runs)
      .Int("--start-seed", "S",
           "start each map at a random spot with room for the robot (drawn with S and the "
           "map's name) instead of its most open spot",
           1, 1000000, &a.start_seed)
      .Switch("--quiet", "no per-scan progress lines", &a.quiet);
  try {
    if (!f.Parse(argc, argv, 3)) return 0;
  } catch (const UsageError& e) {
    return ReportMisuse(e, std::cerr);
  }
  try {
    return Run(a);
  } catch (const std::exception& e) {
    std::cerr << "roomex bench rooms: error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace roomex::app

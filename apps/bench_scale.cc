#include "apps/bench_scale.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "apps/explore.h"
#include "apps/flags.h"
#include "io/formats/atomic_file.h"
#include "io/formats/pcd.h"
#include "io/report/chart.h"
#include "io/report/run_folder.h"
#include "sim/coverage.h"
#include "sim/surface_samples.h"
#include "sim/world.h"
#include "sim/world_generator.h"

namespace roomex::app {
namespace fs = std::filesystem;
namespace {

using Json = nlohmann::ordered_json;

struct ScaleArgs {
  std::vector<int> rooms{4, 16, 64, 256};
  std::vector<std::string> modes{"rooms", "2d", "global3d"};
  bool office = true;
  std::uint32_t seed = 1;
  std::string out;
  std::string config = "configs/default.yaml";
  int global3d_max_rooms = 64;  // above: skipped, its time projected from the smaller runs
  int oracle_max_rooms = 64;    // coverage and the oracle up to this size
  int curve_max_rooms = 16;     // coverage against scans up to this size
  bool keep_runs = false;       // else each run's folder goes once its figures are read
  bool quiet = false;
};

struct Building {
  std::string name;   // "office", "floor_16"
  std::string world;  // its file
  int rooms = 0;      // generated rooms (the office: its 12 rooms)
};

std::vector<int> ParseIntList(const std::string& s) {
  std::vector<int> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    long n = 0;
    if (!ParseInt(item, 2, sim::kMaxGeneratedRooms, &n))
      throw std::invalid_argument("--rooms: '" + item + "' is not a whole number in [2, 1024]");
    v.push_back(static_cast<int>(n));
  }
  if (v.empty()) throw std::invalid_argument("--rooms: empty list");
  return v;
}

std::vector<std::string> ParseModes(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item != "rooms" && item != "rooms_seen" && item != "2d" && item != "global3d")
      throw std::invalid_argument("--modes: '" + item +
                                  "' is not rooms, rooms_seen, 2d or global3d");
    v.push_back(item);
  }
  if (v.empty()) throw std::invalid_argument("--modes: empty list");
  return v;
}

// The child's part: one exploration, its rooms scored, then (when asked) the coverage of
// the scans so far after every k-th scan, into <run>/coverage_vs_scans.json.
int RunChild(const ExploreArgs& a, bool curve) {
  std::ofstream progress(fs::path(a.out_dir).string() + ".progress");
  const ExploreOutcome o = RunSimulatedExploration(a, progress);
  if (!curve) return 0;
  const sim::World world = sim::World::LoadAny(a.world_path, a.floor_plan);
  sim::CoverageOptions c = a.coverage;
  c.tolerance_m = o.report.coverage_tolerance_m > 0 ? o.report.coverage_tolerance_m : 0.4;
  c.curve_tolerances_m = {c.tolerance_m};
  c.Validate();
  sim::CoverageScorer scorer(sim::SampleSurfaces(world.mesh, c), c);
  const int n = o.report.scans;
  const int every = std::max(1, n / 30);
  Json points = Json::array();
  for (int i = 0; i < n; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "scan_%06d.pcd", i);
    const fs::path p = fs::path(o.run_dir) / "scans" / name;
    if (!fs::exists(p)) continue;
    const io::PcdScan s = io::ReadPcd(p.string());
    std::vector<Eigen::Vector3f> world_pts;
    world_pts.reserve(s.points_sensor->size());
    const Eigen::Isometry3f T = s.T_world_sensor.cast<float>();
    for (const auto& q : s.points_sensor->points) world_pts.push_back(T * Eigen::Vector3f(q.x, q.y, q.z));
    scorer.AddPoints(world_pts);
    if ((i + 1) % every == 0 || i + 1 == n) points.push_back({i + 1, scorer.Coverage()});
  }
  Json j = {{"tolerance_m", c.tolerance_m}, {"what", "coverage of the raw returns of the scans so far"},
            {"points", points}};
  io::WriteFileAtomic((fs::path(o.run_dir) / "coverage_vs_scans.json").string(), j.dump(1));
  return 0;
}

std::string LastLine(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// Runs one exploration in a child process; prints its progress every few seconds.
bool RunInChild(const ExploreArgs& a, bool curve, bool quiet, std::string* error) {
  std::cout.flush();
  const pid_t pid = fork();
  if (pid < 0) {
    *error = "fork failed";
    return false;
  }
  if (pid == 0) {
    int rc = 1;
    try {
      rc = RunChild(a, curve);
    } catch (const std::exception& e) {
      std::ofstream(a.out_dir + ".error") << e.what();
    }
    std::_Exit(rc);
  }
  const std::string progress = a.out_dir + ".progress";
  std::string shown;
  int status = 0;
  for (int tick = 0;; ++tick) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    if (!quiet && tick % 50 == 49) {  // every 10 s
      std::string l = LastLine(progress);
      if (l.size() > 110) l = l.substr(0, 110) + "...";
      if (!l.empty() && l != shown) std::cout << "      " << l << "\n" << std::flush;
      shown = l;
    }
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return true;
  std::ifstream err(a.out_dir + ".error");
  std::stringstream ss;
  ss << err.rdbuf();
  *error = ss.str().empty() ? "the run's process ended with status " + std::to_string(status) : ss.str();
  return false;
}

struct Row {
  Building building;
  std::string mode;
  bool ran = false;
  std::string skipped_why;
  Json report;                // report.json
  std::vector<double> decision_ms;  // per scan: the sum of its stages
  Json curve;                 // coverage against scans (or null)
  Json room_score;            // against the true rooms (or null)
};

double Get(const Json& j, const char* key, double fallback = -1.0) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : fallback;
}

Json RowJson(const Row& r) {
  Json j = {{"building", r.building.name}, {"rooms", r.building.rooms}, {"mode", r.mode}};
  if (!r.ran) {
    j["skipped"] = r.skipped_why;
    return j;
  }
  const Json& p = r.report;
  for (const char* k : {"status", "scans", "scans_3d", "path_length_m", "explored_fraction",
                        "reachable_free_area_m2", "coverage", "coverage_oracle", "peak_rss_mb",
                        "peak_rss_exploration_mb", "voxel_model_peak_bytes", "dense_points",
                        "wall_time_s"})
    if (p.contains(k)) j[k] = p[k];
  j["rooms_found"] = p.contains("rooms") ? p["rooms"].size() : 0;
  if (p.contains("memory_peak_bytes")) j["memory_peak_bytes"] = p["memory_peak_bytes"];
  Json stages = Json::object();
  if (p.contains("timing_ms"))
    for (auto it = p["timing_ms"].begin(); it != p["timing_ms"].end(); ++it)
      stages[it.key()] = {{"median", (*it)["median"]}, {"p95", (*it)["p95"]}};
  j["stage_ms"] = stages;
  j["decision_ms"] = {{"median", io::Quantile(r.decision_ms, 0.5)},
                      {"p95", io::Quantile(r.decision_ms, 0.95)}};
  if (!r.room_score.is_null()) j["room_score"] = r.room_score;
  if (!r.curve.is_null()) j["coverage_vs_scans"] = r.curve;
  return j;
}

std::string Fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

}  // namespace

int BenchScale(int argc, char** argv) {
  ScaleArgs a;
  FlagReader f("bench scale",
               "Explores generated office floors of growing size (and the bundled office) in "
               "rooms, 2d and global3d mode, one child process per run, and measures how time "
               "per scan and memory grow with the building. Prints a table and the targets, "
               "writes FILE.json and plots in <FILE stem>_figures/.");
  f.String("--out", "FILE.json", "where the results go", &a.out)
      .Required()
      .Value("--rooms", "N,N,...", "generated building sizes (default 4,16,64,256)",
             [&](const std::string& v) { a.rooms = ParseIntList(v); })
      .Value("--modes", "M,M,...",
             "modes to run (default rooms,2d,global3d; rooms_seen: rooms with the paper's "
             "nbv3d.criterion seen)",
             [&](const std::string& v) { a.modes = ParseModes(v); })
      .Switch("--no-office", "skip the bundled office", &a.office, false)
      .Int("--seed", "S", "seed of the generated floors (default 1)", 0, 4294967295L, &a.seed)
      .String("--config", "PATH", "pipeline config (default configs/default.yaml)", &a.config)
      .Int("--global3d-max-rooms", "N", "global3d only up to N rooms (default 64)", 0, 100000,
           &a.global3d_max_rooms)
      .Int("--oracle-max-rooms", "N", "coverage and oracle only up to N rooms (default 64)", 0,
           100000, &a.oracle_max_rooms)
      .Int("--curve-max-rooms", "N", "coverage against scans only up to N rooms (default 16)", 0,
           100000, &a.curve_max_rooms)
      .Switch("--keep-runs",
              "keep each run's folder (scans, exports, figures) in <FILE stem>_runs/; without "
              "it a folder is removed once its numbers are read (a failed run's stays), as a "
              "256-room run's folders take gigabytes",
              &a.keep_runs)
      .Switch("--quiet", "no progress lines", &a.quiet);
  if (!f.Parse(argc, argv, 3)) return 0;
  return f.Run([&] {
    const auto t0 = std::chrono::steady_clock::now();
    const fs::path out(a.out);
    const fs::path stem = out.parent_path() / out.stem();
    const fs::path worlds = stem.string() + "_worlds", runs = stem.string() + "_runs",
                   figures = stem.string() + "_figures";
    for (const fs::path& d : {worlds, runs, figures}) fs::create_directories(d);

    std::vector<Building> buildings;
    if (a.office) buildings.push_back({"office", "data/worlds/office.yaml", 12});
    for (const int n : a.rooms) {
      sim::GeneratorOptions g;
      g.rooms = n;
      g.seed = a.seed;
      const sim::GeneratedFloor floor = sim::GenerateOfficeFloor(g);
      const std::string path = (worlds / ("floor_" + std::to_string(n) + ".yaml")).string();
      io::WriteFileAtomic(path, floor.yaml);
      buildings.push_back({"floor_" + std::to_string(n), path, n});
    }

    std::vector<Row> rows;
    const int total = static_cast<int>(buildings.size() * a.modes.size());
    int k = 0;
    bool failed = false;
    std::cout << "roomex bench scale: " << buildings.size() << " buildings x " << a.modes.size()
              << " modes, config " << a.config << "\n";
    for (const Building& b : buildings) {
      for (const std::string& mode : a.modes) {
        ++k;
        Row row;
        row.building = b;
        row.mode = mode;
        const bool generated = b.name != "office";
        if (mode == "global3d" && generated && b.rooms > a.global3d_max_rooms) {
          row.skipped_why = "global3d above --global3d-max-rooms " + std::to_string(a.global3d_max_rooms);
          rows.push_back(row);
          continue;
        }
        ExploreArgs e;
        e.world_path = b.world;
        e.config_path = a.config;
        e.mode = mode == "rooms" || mode == "rooms_seen" ? ExploreMode::kRooms
                 : mode == "2d"                          ? ExploreMode::k2d
                                                         : ExploreMode::kGlobal3d;
        // rooms_seen: the rooms mode with the paper's criterion, for the comparison.
        if (mode == "rooms_seen") e.criterion = Nbv3dOptions::Criterion::kSeen;
        e.out_dir = (runs / (b.name + "_" + mode)).string();
        e.force = true;
        e.figure_per_scan = false;
        e.quiet = false;  // progress goes to <run>.progress
        e.score_coverage = !generated || b.rooms <= a.oracle_max_rooms;
        e.oracle = e.score_coverage;
        e.oracle_cache_dir = (runs / ".oracle").string();
        const bool curve = !generated || b.rooms <= a.curve_max_rooms;
        if (!a.quiet)
          std::cout << "[" << k << "/" << total << "] " << b.name << " " << mode << "\n" << std::flush;
        std::string error;
        std::error_code ec;
        if (!RunInChild(e, curve, a.quiet, &error)) {
          std::cout << "  " << b.name << " " << mode << ": failed: " << error << "\n";
          row.skipped_why = "failed: " + error;
          failed = true;
          rows.push_back(row);  // its folder stays: the failure's evidence
          continue;
        }
        row.ran = true;
        std::ifstream(fs::path(e.out_dir) / "report.json") >> row.report;
        std::ifstream dec(fs::path(e.out_dir) / "decisions.jsonl");
        for (std::string line; std::getline(dec, line);) {
          if (line.empty()) continue;
          const Json d = Json::parse(line, nullptr, false);
          if (d.is_discarded() || !d.contains("times_ms")) continue;
          double sum = 0;
          for (auto it = d["times_ms"].begin(); it != d["times_ms"].end(); ++it) sum += it->get<double>();
          row.decision_ms.push_back(sum);
        }
        const fs::path cv = fs::path(e.out_dir) / "coverage_vs_scans.json";
        if (fs::exists(cv)) std::ifstream(cv) >> row.curve;
        if (!a.keep_runs) fs::remove_all(e.out_dir, ec);
        if (row.report.contains("room_score")) row.room_score = row.report["room_score"];
        const Json& p = row.report;
        std::cout << "  " << std::left << std::setw(10) << b.name << " " << std::setw(8) << mode
                  << " " << std::setw(9) << p.value("status", "?") << " scans " << std::setw(4)
                  << p.value("scans", 0) << " path " << Fmt("%6.0f", Get(p, "path_length_m"))
                  << " m  explored " << Fmt("%5.1f", 100 * Get(p, "explored_fraction")) << "%"
                  << "  coverage " << (Get(p, "coverage") >= 0 ? Fmt("%.3f", Get(p, "coverage")) : "  -  ")
                  << " / oracle " << (Get(p, "coverage_oracle") >= 0 ? Fmt("%.3f", Get(p, "coverage_oracle")) : "  -  ")
                  << "  decision " << Fmt("%5.0f", io::Quantile(row.decision_ms, 0.5)) << "/"
                  << Fmt("%.0f", io::Quantile(row.decision_ms, 0.95)) << " ms  RSS "
                  << Fmt("%5.0f", Get(p, "peak_rss_mb")) << " MB  wall "
                  << Fmt("%5.0f", Get(p, "wall_time_s")) << " s";
        if (!row.room_score.is_null())
          std::cout << "  rooms " << row.room_score["detected_rooms"].get<int>() << "/"
                    << row.room_score["true_rooms"].get<int>() << " P "
                    << Fmt("%.3f", row.room_score["precision_room_mean"].get<double>()) << " R "
                    << Fmt("%.3f", row.room_score["recall_room_mean"].get<double>());
        std::cout << "\n" << std::flush;
        rows.push_back(std::move(row));
      }
    }

    // The targets.
    auto find = [&](const std::string& building, const std::string& mode) -> const Row* {
      for (const Row& r : rows)
        if (r.ran && r.building.name == building && r.mode == mode) return &r;
      return nullptr;
    };
    Json targets = Json::array();
    auto target = [&](const std::string& what, double value, double limit, bool below) {
      const bool ok = below ? value <= limit : value >= limit;
      targets.push_back({{"target", what}, {"value", value}, {"limit", limit}, {"met", ok}});
      std::cout << "  " << (ok ? "met   " : "MISSED") << "  " << what << ": " << Fmt("%.3f", value)
                << (below ? " (at most " : " (at least ") << Fmt("%.3g", limit) << ")\n";
    };
    std::cout << "\ntargets:\n";
    const int big = *std::max_element(a.rooms.begin(), a.rooms.end());
    const std::string big_name = "floor_" + std::to_string(big);
    if (const Row *hi = find(big_name, "rooms"), *lo = find("floor_16", "rooms"); hi && lo && big > 16) {
      const double med = io::Quantile(hi->decision_ms, 0.5) / io::Quantile(lo->decision_ms, 0.5);
      const double p95 = io::Quantile(hi->decision_ms, 0.95) / io::Quantile(lo->decision_ms, 0.95);
      target("rooms, decision time per scan, median, " + std::to_string(big) + " / 16 rooms", med, 1.25, true);
      target("rooms, decision time per scan, p95, " + std::to_string(big) + " / 16 rooms", p95, 1.25, true);
      target("rooms, peak RSS, " + std::to_string(big) + " / 16 rooms",
             Get(hi->report, "peak_rss_mb") / Get(lo->report, "peak_rss_mb"), 1.25, true);
      if (big >= 256) {
        target("rooms, " + big_name + " wall time, minutes", Get(hi->report, "wall_time_s") / 60, 30, true);
        target("rooms, " + big_name + " peak RSS, MB", Get(hi->report, "peak_rss_mb"), 500, true);
      }
    }
    if (const Row *hi = find("floor_64", "global3d"), *lo = find("floor_16", "global3d"); hi && lo) {
      std::cout << "  (global3d 64 / 16 rooms: decision median "
                << Fmt("%.2f", io::Quantile(hi->decision_ms, 0.5) / io::Quantile(lo->decision_ms, 0.5))
                << "x, p95 "
                << Fmt("%.2f", io::Quantile(hi->decision_ms, 0.95) / io::Quantile(lo->decision_ms, 0.95))
                << "x, peak RSS "
                << Fmt("%.2f", Get(hi->report, "peak_rss_mb") / Get(lo->report, "peak_rss_mb")) << "x)\n";
    }
    for (const Building& b : buildings) {
      const Row *r = find(b.name, "rooms"), *g = find(b.name, "global3d");
      if (!r || !g || Get(r->report, "coverage") < 0 || Get(g->report, "coverage") <= 0) continue;
      target(b.name + ": rooms coverage / global3d coverage",
             Get(r->report, "coverage") / Get(g->report, "coverage"), 0.98, false);
      target(b.name + ": rooms path / global3d path, m/m",
             Get(r->report, "path_length_m") / Get(g->report, "path_length_m"), 1.0, true);
    }
    if (const Row* r = find("office", "rooms"); r && r->report.contains("timing_ms") &&
                                                r->report["timing_ms"].contains("nbv3d"))
      target("office, rooms: 3D next best view per scan, p95 ms",
             r->report["timing_ms"]["nbv3d"]["p95"].get<double>(), 100, true);
    // global3d above its limit: its wall time projected from the two largest runs
    // (a power law in the number of rooms).
    std::vector<std::pair<double, double>> g3;
    for (const Row& r : rows)
      if (r.ran && r.mode == "global3d" && r.building.name != "office")
        g3.emplace_back(r.building.rooms, Get(r.report, "wall_time_s"));
    Json projections = Json::array();
    if (g3.size() >= 2) {
      std::sort(g3.begin(), g3.end());
      const auto [n0, t0s] = g3[g3.size() - 2];
      const auto [n1, t1s] = g3.back();
      const double alpha = std::log(t1s / t0s) / std::log(n1 / n0);
      for (const Row& r : rows)
        if (!r.ran && r.mode == "global3d" && r.building.name != "office") {
          const double t = t1s * std::pow(r.building.rooms / n1, alpha);
          projections.push_back({{"rooms", r.building.rooms}, {"projected_wall_time_s", t}});
          std::cout << "  global3d on " << r.building.name << ": skipped, projected wall time "
                    << Fmt("%.0f", t / 60) << " min (t ~ rooms^" << Fmt("%.2f", alpha) << ")\n";
        }
    }

    // The plots.
    auto by_size = [&](const std::string& mode, auto value) {
      io::ChartSeries s{mode, {}};
      for (const Row& r : rows)
        if (r.ran && r.mode == mode && r.building.name != "office")
          s.points.emplace_back(r.building.rooms, value(r));
      return s;
    };
    io::LineChart time_chart{"decision time per scan against building size (solid median, dashed p95)",
                             "rooms", "ms per scan", true, true, {}};
    io::LineChart rss_chart{"peak memory against building size", "rooms", "peak RSS, MB", true, false, {}};
    for (std::size_t i = 0; i < a.modes.size(); ++i) {
      const std::string& m = a.modes[i];
      io::ChartSeries median = by_size(m, [](const Row& r) { return io::Quantile(r.decision_ms, 0.5); });
      io::ChartSeries p95 = by_size(m, [](const Row& r) { return io::Quantile(r.decision_ms, 0.95); });
      median.color = p95.color = static_cast<int>(i);
      p95.name += " p95";
      p95.dashed = true;
      time_chart.series.push_back(median);
      time_chart.series.push_back(p95);
      rss_chart.series.push_back(by_size(m, [](const Row& r) { return Get(r.report, "peak_rss_mb"); }));
    }
    io::LineChart cov_chart{"coverage against scans", "scans", "coverage", false, false, {}};
    for (const Row& r : rows) {
      if (!r.ran || r.curve.is_null() || !r.curve.contains("points")) continue;
      io::ChartSeries s{r.building.name + " " + r.mode, {}};
      s.dashed = r.building.name != "office";
      for (const auto& p : r.curve["points"]) s.points.emplace_back(p[0].get<double>(), p[1].get<double>());
      cov_chart.series.push_back(s);
    }
    // The office's coverage against the tolerance, per mode, and the oracle's.
    io::LineChart tol_chart{"office: coverage of the true surfaces against the tolerance",
                            "tolerance (m)", "covered fraction", true, false, {}};
    auto curve_of = [](const Json& c) {
      std::vector<std::pair<double, double>> pts;
      if (c.is_array())
        for (const auto& p : c) pts.emplace_back(p["tolerance_m"].get<double>(), p["coverage"].get<double>());
      return pts;
    };
    for (const Row& r : rows) {
      if (!r.ran || r.building.name != "office" || !r.report.contains("coverage_curve")) continue;
      if (tol_chart.series.empty() && r.report.contains("coverage_oracle_curve"))
        tol_chart.series.push_back({"oracle", curve_of(r.report["coverage_oracle_curve"]), true});
      tol_chart.series.push_back({r.mode, curve_of(r.report["coverage_curve"])});
    }
    if (!tol_chart.series.empty())
      io::WriteFileAtomic((figures / "coverage_vs_tolerance.svg").string(), io::LineChartSvg(tol_chart));
    io::WriteFileAtomic((figures / "decision_time.svg").string(), io::LineChartSvg(time_chart));
    io::WriteFileAtomic((figures / "peak_memory.svg").string(), io::LineChartSvg(rss_chart));
    io::WriteFileAtomic((figures / "coverage_vs_scans.svg").string(), io::LineChartSvg(cov_chart));

    Json j = {{"bench", "scale"}, {"config", a.config}, {"seed", a.seed}, {"runs", Json::array()},
              {"targets", targets}, {"global3d_projections", projections}};
    for (const Row& r : rows) j["runs"].push_back(RowJson(r));
    j["total_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    io::WriteFileAtomic(a.out, j.dump(1));
    std::cout << "\nresults: " << a.out << "\nfigures: " << figures.string() << "/\ntotal "
              << Fmt("%.0f", j["total_s"].get<double>()) << " s\n";
    return failed ? 1 : 0;
  });
}

}  // namespace roomex::app

#include "apps/explore.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/config/config.h"
#include "io/formats/pcd.h"
#include "io/formats/ply.h"
#include "stages/register.h"
#include "sim/world_generator.h"
#include "sim/world.h"
#include "stages/ring.h"
#include "stages/rooms.h"
#include "tests/sim/png_encoder.h"

namespace roomex::app {
namespace {
namespace fs = std::filesystem;
const std::string kSrc = ROOMEX_SOURCE_DIR;

int CountLines(const fs::path& p) {
  std::ifstream in(p);
  std::string l;
  int n = 0;
  while (std::getline(in, l)) ++n;
  return n;
}

ExploreArgs Args(const std::string& world, const std::string& out) {
  ExploreArgs a;
  a.world_path = kSrc + "/data/worlds/" + world;
  a.config_path = kSrc + "/configs/default.yaml";
  a.out_dir = (fs::path(::testing::TempDir()) / out).string();
  fs::remove_all(a.out_dir);
  a.figure_per_scan = true;
  a.quiet = true;
  a.oracle_cache_dir = (fs::path(::testing::TempDir()) / "oracle_cache").string();
  return a;
}

// A world the robot cannot explore used to end "done, 0% explored" with exit 0.
TEST(ExploreBoundsTest, AWorldTheRobotCannotExploreIsAnErrorSayingWhy) {
  const std::pair<std::string, std::string> worlds[] = {
      {"outside", "start: [10, 2, 0]\nwalls:\n  - points: [[0, 0], [4, 0], [4, 4], [0, 4]]\n"
                  "    closed: true\n"},
      {"far_outside", "start: [2000, 2, 0]\nwalls:\n  - points: [[0, 0], [4, 0], [4, 4], [0, 4]]\n"
                      "    closed: true\n"},
      {"low_walls", "start: [2, 2, 0]\nwalls:\n  - points: [[0, 0], [4, 0], [4, 4], [0, 4]]\n"
                    "    closed: true\n    height_m: 0.5\nceiling: false\n"},
  };
  std::vector<std::pair<std::string, std::string>> files;
  for (const auto& [name, yaml] : worlds) files.emplace_back(name + ".yaml", yaml);
  // A floor plan with no walls at all.
  files.emplace_back("all_white.png", test::EncodePng(40, 40, std::vector<std::uint8_t>(1600, 255)));
  for (const auto& [name, bytes] : files) {
    const std::string path = (fs::path(::testing::TempDir()) / ("unexplorable_" + name)).string();
    std::ofstream(path, std::ios::binary) << bytes;
    ExploreArgs a = Args("two_rooms.yaml", "explore_unexplorable_" + name.substr(0, name.find('.')));
    a.world_path = path;
    a.oracle = false;
    std::ostringstream progress;
    try {
      RunSimulatedExploration(a, progress);
      ADD_FAILURE() << name << ": explored";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_TRUE(what.find("no free space") != std::string::npos ||
                  what.find("nothing to explore") != std::string::npos)
          << name << ": " << what;
    }
  }
}

TEST(ExploreTest, SmallWorldEndsDoneWithTheReachableAreaExplored) {
  const ExploreArgs a = Args("two_rooms.yaml", "explore_two_rooms");
  std::ostringstream progress;
  const ExploreOutcome o = RunSimulatedExploration(a, progress);
  EXPECT_EQ(o.report.status, "done");
  EXPECT_GT(o.report.reachable_free_area_m2, 25.0);
  EXPECT_GE(o.report.explored_area_m2, 0.95 * o.report.reachable_free_area_m2);
  EXPECT_GT(o.report.path_length_m, 1.0);

  const fs::path dir = a.out_dir;
  const auto report = nlohmann::json::parse(std::ifstream(dir / "report.json"));
  for (const char* key : {"status", "scans", "path_length_m", "explored_area_m2",
                          "reachable_free_area_m2", "timing_ms"})
    EXPECT_TRUE(report.contains(key)) << key;
  EXPECT_TRUE(report["timing_ms"].contains("polygon"));
  EXPECT_TRUE(report["timing_ms"]["polygon"].contains("median"));
  EXPECT_TRUE(report["timing_ms"]["polygon"].contains("max"));
  const int scans = report["scans"];
  EXPECT_EQ(CountLines(dir / "scans" / "poses.txt"), scans);
  int pcds = 0;
  for (const auto& e : fs::directory_iterator(dir / "scans")) pcds += e.path().extension() == ".pcd";
  EXPECT_EQ(pcds, scans);
  EXPECT_GE(CountLines(dir / "decisions.jsonl"), scans);
  EXPECT_TRUE(fs::exists(dir / "figures" / "final.svg"));
  EXPECT_TRUE(fs::exists(dir / "figures" / "scan_001.svg"));
}

TEST(ExploreTest, MaxScansStopsEarly) {
  ExploreArgs a = Args("office.yaml", "explore_max");
  a.max_scans = 2;
  std::ostringstream progress;
  a.quiet = false;
  const ExploreOutcome o = RunSimulatedExploration(a, progress);
  EXPECT_EQ(o.report.status, "max_scans");
  EXPECT_EQ(o.report.scans, 2);
  EXPECT_NE(progress.str().find("[scan   2/2]"), std::string::npos) << progress.str();
}

TEST(ExploreTest, WrongConfigKeyIsAClearErrorAndANonZeroExit) {
  const fs::path cfg = fs::path(::testing::TempDir()) / "bad_key.yaml";
  std::ofstream(cfg) << "vectorize:\n  delta_rho: 0.1\n";
  ExploreArgs a = Args("two_rooms.yaml", "explore_bad");
  a.config_path = cfg.string();
  std::ostringstream progress;
  try {
    RunSimulatedExploration(a, progress);
    FAIL() << "expected a config error";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("vectorize.delta_rho"), std::string::npos) << e.what();
  }
  std::string c = cfg.string(), w = kSrc + "/data/worlds/two_rooms.yaml",
              out = (fs::path(::testing::TempDir()) / "explore_bad2").string();
  const char* argv[] = {"roomex", "explore", "--world", w.c_str(), "--config", c.c_str(),
                        "--out", out.c_str(), "--quiet"};
  EXPECT_NE(Main(9, const_cast<char**>(argv)), 0);
}

TEST(ExploreTest, CommandLineMisuseIsAUsageError) {
  const char* a1[] = {"roomex", "explore", "--max-scans", "many"};
  EXPECT_EQ(Main(4, const_cast<char**>(a1)), 2);
  const char* a2[] = {"roomex", "explore", "--colour", "red"};
  EXPECT_EQ(Main(4, const_cast<char**>(a2)), 2);
  const char* a3[] = {"roomex", "fly"};
  EXPECT_EQ(Main(2, const_cast<char**>(a3)), 2);
  const char* a4[] = {"roomex", "explore", "--mode", "rooms", "--world", "nowhere.yaml"};
  EXPECT_NE(Main(6, const_cast<char**>(a4)), 0);
}

// The default office world, explored once in each mode the issue compares. One test,
// so that the two explorations and the oracle run once (CTest runs every test in a
// process of its own); the oracle is computed for the first run and cached.
TEST(ExploreTest, OfficeRoomsModeVs2dMode) {
  ExploreOutcome runs[2];
  std::string dirs[2];
  for (int k = 0; k < 2; ++k) {
    const ExploreMode mode = k == 0 ? ExploreMode::kRooms : ExploreMode::k2d;
    ExploreArgs a = Args("office.yaml", std::string("office_") + ToString(mode));
    a.figure_per_scan = false;
    a.mode = mode;
    std::ostringstream progress;
    runs[k] = RunSimulatedExploration(a, progress);
    dirs[k] = a.out_dir;
  }
  const io::RunReport& rooms = runs[0].report;
  const io::RunReport& flat = runs[1].report;
  const std::string& rooms_dir = dirs[0];

  // 2D alone ends done with the free area explored, and holds no voxel model.
  EXPECT_EQ(flat.status, "done");
  EXPECT_GE(flat.explored_area_m2, 0.95 * flat.reachable_free_area_m2);
  EXPECT_LT(flat.scans, 120);
  EXPECT_EQ(flat.scans_3d, 0);
  EXPECT_EQ(flat.voxel_model_peak_bytes, 0u);

  // Rooms mode ends done, every detected room explored in 3D and closed.
  EXPECT_EQ(rooms.status, "done");
  EXPECT_GE(rooms.explored_area_m2, 0.95 * rooms.reachable_free_area_m2);
  ASSERT_EQ(rooms.room_progress.size(), rooms.rooms.size());
  ASSERT_GE(rooms.rooms.size(), 5u);
  for (std::size_t i = 0; i < rooms.room_progress.size(); ++i) {
    const RoomProgress& p = rooms.room_progress[i];
    EXPECT_EQ(p.status, RoomProgress::Status::kDone) << "room " << i;
    EXPECT_GE(p.scans_integrated, 1) << "room " << i;
    EXPECT_GE(p.unseen_at_start, p.unseen_at_end) << "room " << i;
    EXPECT_GT(p.model_bytes, 0u);
    EXPECT_LE(p.model_bytes, rooms.voxel_model_peak_bytes);
    // The reason is exact: below V_min means the best single candidate saw fewer than
    // V_min voxels (PS, the union over candidates, may be more); the scan limit means
    // that many 3D scans were taken (replans after an unreachable goal are not scans).
    EXPECT_NE(p.closed_because, RoomProgress::ClosedBecause::kOpen) << "room " << i;
    if (p.closed_because == RoomProgress::ClosedBecause::kBelowVmin) {
      EXPECT_GE(p.best_visible_at_end, 0) << "room " << i;
      EXPECT_LT(p.best_visible_at_end, Nbv3dOptions{}.VMin()) << "room " << i;
    }
    if (p.closed_because == RoomProgress::ClosedBecause::kScanLimit) {
      EXPECT_EQ(p.scans_3d, 12) << "room " << i;
    }
    EXPECT_LE(p.scans_3d, 12) << "room " << i;
    const std::string id = std::to_string(i);
    EXPECT_TRUE(fs::exists(fs::path(rooms_dir) / "model" / ("room_" + id + ".ot")));
    EXPECT_TRUE(fs::exists(fs::path(rooms_dir) / "figures" / ("room_" + id + "_voxels.svg")));
  }
  EXPECT_GT(rooms.scans_3d, 0);

  // Its dense model covers more of the true surfaces than 2D alone, and at least 95% of
  // what scans from every reachable position cover.
  ASSERT_GE(rooms.coverage, 0.0);
  ASSERT_GT(rooms.coverage_oracle, 0.0);
  EXPECT_DOUBLE_EQ(rooms.coverage_oracle, flat.coverage_oracle);  // one oracle, cached
  EXPECT_GT(rooms.coverage, flat.coverage);
  EXPECT_GE(rooms.coverage, 0.95 * rooms.coverage_oracle);
  EXPECT_LE(rooms.coverage, rooms.coverage_oracle + 0.01);
  EXPECT_GT(rooms.oracle_positions, 100);
  for (const char* f : {"dense.ply", "dense.pcd", "building.ot", "building.bt"})
    EXPECT_TRUE(fs::exists(fs::path(rooms_dir) / "model" / f)) << f;
  EXPECT_TRUE(fs::exists(fs::path(rooms_dir) / "figures" / "coverage.png"));
  // Scored at the dense model's scale (two 0.02 m voxel edges), room by room, worst first.
  EXPECT_DOUBLE_EQ(rooms.coverage_tolerance_m, 0.04);
  ASSERT_GE(rooms.coverage_by_room.size(), 8u);
  for (std::size_t i = 0; i < rooms.coverage_by_room.size(); ++i) {
    EXPECT_GT(rooms.coverage_by_room[i].samples, 0);
    EXPECT_GE(rooms.coverage_by_room[i].of_oracle, 0.0);
    if (i > 0) {
      EXPECT_LE(rooms.coverage_by_room[i - 1].of_oracle, rooms.coverage_by_room[i].of_oracle);
    }
  }
  EXPECT_TRUE(fs::exists(fs::path(rooms_dir) / "figures" / "coverage_rooms.svg"));
  EXPECT_TRUE(fs::exists(fs::path(rooms_dir) / "figures" / "coverage_curve.svg"));
  const auto report = nlohmann::json::parse(std::ifstream(fs::path(rooms_dir) / "report.json"));
  for (const char* key : {"coverage", "coverage_oracle", "coverage_curve", "coverage_by_room", "peak_rss_mb",
                          "voxel_model_peak_bytes", "room_3d", "time_per_scan_ms"})
    EXPECT_TRUE(report.contains(key)) << key;
  EXPECT_GT(report["peak_rss_mb"].get<double>(), 1.0);

  // Room detection: most rooms are found, each detected room lies in one true room
  // (>= 80% of its area), and no true room is detected twice.
  const sim::World world = sim::LoadYamlWorld(kSrc + "/data/worlds/office.yaml");
  ASSERT_GE(world.rooms.size(), 8u);
  EXPECT_GE(rooms.rooms.size(), world.rooms.size() / 2);
  std::vector<int> hits(world.rooms.size(), 0);
  for (const Room& room : rooms.rooms) {
    double best = 0;
    int best_k = -1;
    for (std::size_t k = 0; k < world.rooms.size(); ++k) {
      const double inter = IntersectionAreaM2(room.polygon, world.rooms[k].polygon);
      if (inter > best) best = inter, best_k = static_cast<int>(k);
    }
    ASSERT_GE(best_k, 0);
    EXPECT_GE(best, 0.8 * room.area_m2) << "room " << room.id << " straddles true rooms";
    ++hits[best_k];
    EXPECT_GE(room.detected_at_scan, 0);
    EXPECT_NEAR(room.cuboid.max().z(), 2.6, 1e-9);
  }
  for (std::size_t k = 0; k < hits.size(); ++k)
    EXPECT_LE(hits[k], 1) << world.rooms[k].name << " detected twice";
  ASSERT_EQ(report["rooms"].size(), rooms.rooms.size());
  EXPECT_TRUE(fs::exists(fs::path(rooms_dir) / "figures" / "rooms.svg"));
  // decisions.jsonl logs U, PP and PS for every 3D decision (the paper's Table 1).
  std::ifstream in(fs::path(rooms_dir) / "decisions.jsonl");
  std::string line;
  int logged_3d = 0;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    if (!j.contains("nbv3d")) continue;
    ++logged_3d;
    for (const char* key : {"U", "PP", "PS"}) EXPECT_TRUE(j["nbv3d"].contains(key));
  }
  EXPECT_GE(logged_3d, static_cast<int>(rooms.rooms.size()));
}

// Room detection alone (the 3D phase off, no coverage scoring) on `world`.
ExploreOutcome DetectRoomsOnly(const std::string& world, const std::string& out) {
  ExploreArgs a = Args(world, out);
  a.figure_per_scan = false;
  a.score_coverage = false;
  a.rooms_in_3d = false;
  std::ostringstream progress;
  return RunSimulatedExploration(a, progress);
}

TEST(ExploreTest, RoomsWithout3dDetectsRoomsButTakesNo3dViews) {
  const ExploreOutcome o = DetectRoomsOnly("two_rooms.yaml", "two_rooms_no3d");
  EXPECT_EQ(o.report.status, "done");
  EXPECT_GE(o.report.rooms.size(), 1u);
  EXPECT_EQ(o.report.scans_3d, 0);
  EXPECT_EQ(o.report.voxel_model_peak_bytes, 0u);
  for (const RoomProgress& p : o.report.room_progress)
    EXPECT_EQ(p.status, RoomProgress::Status::kPending);
}

// Cubicles whose whole front is open onto a corridor (data/worlds/cubicles.yaml): no
// loop of walls closes them, so Algorithm 1 alone finds none; the grid detector finds
// each, as its own room, and every explored cell ends in a room.
TEST(ExploreTest, OpenFrontCubiclesAreFoundBeyondAlgorithm1) {
  const ExploreOutcome o = DetectRoomsOnly("cubicles.yaml", "cubicles_rooms");
  EXPECT_EQ(o.report.status, "done");
  std::vector<int> room_of(5, -1);
  for (int c = 0; c < 5; ++c)
    for (const Room& r : o.report.rooms)
      if (PointInRing(r.polygon, {1.5 + 3.0 * c, 2.0})) {
        EXPECT_EQ(room_of[c], -1) << "cubicle " << c << " is in one room";
        room_of[c] = r.id;
        EXPECT_NE(r.source, Room::Source::kWallLoop) << "Algorithm 1 cannot close it";
      }
  for (int c = 0; c < 5; ++c) {
    EXPECT_GE(room_of[c], 0) << "cubicle " << c << " found";
    for (int d = 0; d < c; ++d) EXPECT_NE(room_of[c], room_of[d]) << c << " and " << d;
  }
  // Both offices (closed by doors) too.
  for (const Vec2& office : {Vec2(3.5, 8.0), Vec2(11.0, 8.0)}) {
    bool found = false;
    for (const Room& r : o.report.rooms) found |= PointInRing(r.polygon, office);
    EXPECT_TRUE(found) << office.transpose();
  }
}

TEST(ExploreTest, Global3dModeBuildsOneModelOfEverythingAndEndsDone) {
  ExploreArgs rooms_args = Args("two_rooms.yaml", "two_rooms_rooms");
  rooms_args.figure_per_scan = false;
  rooms_args.oracle_cache_dir = (fs::path(::testing::TempDir()) / "oracle_cache").string();
  ExploreArgs global = rooms_args;
  global.out_dir = (fs::path(::testing::TempDir()) / "two_rooms_global3d").string();
  fs::remove_all(global.out_dir);
  global.mode = ExploreMode::kGlobal3d;
  std::ostringstream progress;
  const ExploreOutcome g = RunSimulatedExploration(global, progress);
  const ExploreOutcome r = RunSimulatedExploration(rooms_args, progress);
  EXPECT_EQ(g.report.status, "done");
  EXPECT_GT(g.report.scans_3d, 0);
  EXPECT_TRUE(g.report.rooms.empty());
  // One model over everything explored is larger than the largest room's.
  EXPECT_GT(g.report.voxel_model_peak_bytes, r.report.voxel_model_peak_bytes);
  ASSERT_GT(g.report.coverage_oracle, 0.0);
  EXPECT_GE(g.report.coverage, 0.9 * g.report.coverage_oracle);
  for (const char* f : {"dense.ply", "dense.pcd", "building.ot", "building.bt"})
    EXPECT_TRUE(fs::exists(fs::path(global.out_dir) / "model" / f)) << f;
}

// The dense model goes to disk tile by tile while the robot is away (issue 12): on a
// small generated building, the model/dense.ply assembled from those tiles holds exactly
// the points of a run that kept the whole model in memory, and the pcd says the same.
TEST(ExploreTest, TheDenseModelAssembledFromDiskEqualsTheOneHeldInMemory) {
  sim::GeneratorOptions g;
  g.rooms = 4;
  g.seed = 3;
  const std::string world = (fs::path(::testing::TempDir()) / "generated_4.yaml").string();
  std::ofstream(world) << sim::GenerateOfficeFloor(g).yaml;
  auto run = [&](const std::string& name, int spill_after_scans, double memory_max_mb) {
    const fs::path cfg = fs::path(::testing::TempDir()) / (name + ".yaml");
    std::ofstream(cfg) << "dense:\n  spill_after_scans: " << spill_after_scans
                       << "\n  memory_max_mb: " << memory_max_mb << "\n";
    ExploreArgs a = Args("two_rooms.yaml", name);
    a.world_path = world;
    a.config_path = cfg.string();
    a.figure_per_scan = false;
    a.score_coverage = false;
    std::ostringstream progress;
    const ExploreOutcome o = RunSimulatedExploration(a, progress);
    EXPECT_EQ(o.report.status, "done") << name;
    return o;
  };
  const ExploreOutcome memory = run("dense_in_memory", 100000, 1e6);
  const ExploreOutcome disk = run("dense_on_disk", 1, 48);
  EXPECT_EQ(memory.report.dense_tiles_spilled, 0);
  EXPECT_GT(disk.report.dense_tiles_spilled, 5);
  EXPECT_LT(disk.report.memory_peak_bytes.at("dense_model"),
            memory.report.memory_peak_bytes.at("dense_model"));
  auto points = [](const ExploreOutcome& o, const std::string& file) {
    const fs::path p = fs::path(o.run_dir) / "model" / file;
    const Cloud::Ptr c = file.size() > 4 && file.substr(file.size() - 4) == ".ply"
                             ? io::ReadPly(p.string()).points
                             : io::ReadPcd(p.string()).points_sensor;
    std::vector<std::array<float, 3>> v;
    for (const auto& q : c->points) v.push_back({q.x, q.y, q.z});
    std::sort(v.begin(), v.end());
    return v;
  };
  const auto held = points(memory, "dense.ply");
  ASSERT_GT(held.size(), 100000u);
  EXPECT_EQ(held.size(), memory.report.dense_points);
  EXPECT_EQ(points(disk, "dense.ply"), held);
  EXPECT_EQ(points(disk, "dense.pcd"), held);
  EXPECT_FALSE(fs::exists(fs::path(disk.run_dir) / "dense_tiles"));  // scratch, removed
}

}  // namespace
}  // namespace roomex::app

namespace roomex::app {
namespace {

// Odometry drift (issue 14): the pipeline sees the odometry's poses. Registered, the
// poses it uses are much nearer the truth than the odometry's, and the exploration still
// ends done with its rooms found; unregistered, the poses are the odometry's own.
TEST(ExploreDriftTest, RegistrationKeepsTheDriftingPosesNearTheTruth) {
  sim::GeneratorOptions g;
  g.rooms = 4;
  g.seed = 3;
  const std::string world = (fs::path(::testing::TempDir()) / "drift_world_4.yaml").string();
  std::ofstream(world) << sim::GenerateOfficeFloor(g).yaml;
  auto run = [&](const std::string& name, double drift, bool registration) {
    ExploreArgs a = Args("two_rooms.yaml", name);
    a.world_path = world;
    a.figure_per_scan = false;
    a.score_coverage = false;
    a.drift = drift;
    a.register_scans = registration;
    std::ostringstream progress;
    return RunSimulatedExploration(a, progress);
  };
  const ExploreOutcome exact = run("drift_none", 0.0, false);
  const ExploreOutcome registered = run("drift_registered", 1.0, true);
  const ExploreOutcome drifting = run("drift_unregistered", 1.0, false);

  EXPECT_TRUE(exact.report.pose_errors.empty());  // nothing to measure: the true poses
  ASSERT_EQ(registered.report.status, "done");
  const TrajectoryError& odometry = registered.report.pose_errors.at("reported_vs_truth");
  const TrajectoryError& used = registered.report.pose_errors.at("used_vs_truth");
  EXPECT_GT(odometry.rmse_m, 0.2);
  EXPECT_LT(used.rmse_m, 0.7 * odometry.rmse_m);
  EXPECT_LT(used.rmse_yaw_deg, 0.7 * odometry.rmse_yaw_deg);
  EXPECT_GT(registered.report.registration_status.at("registered"),
            registered.report.scans * 3 / 4);
  EXPECT_NEAR(registered.report.explored_area_m2, exact.report.explored_area_m2,
              0.05 * exact.report.explored_area_m2);
  ASSERT_GE(exact.report.room_score.detected_rooms, 1);
  EXPECT_NEAR(registered.report.room_score.recall_room_mean,
              exact.report.room_score.recall_room_mean, 0.1);

  // Without registration the same drift reaches the map unchanged.
  EXPECT_TRUE(drifting.report.registration_status.empty());
  ASSERT_TRUE(drifting.report.pose_errors.count("reported_vs_truth"));
  EXPECT_EQ(drifting.report.pose_errors.count("used_vs_truth"), 0u);
  EXPECT_GT(drifting.report.pose_errors.at("reported_vs_truth").rmse_m, 0.2);

  const fs::path dir = registered.run_dir;
  EXPECT_TRUE(fs::exists(dir / "figures" / "poses.svg"));
  EXPECT_EQ(CountLines(dir / "model" / "poses_registered.txt"), registered.report.scans);
  const auto report = nlohmann::json::parse(std::ifstream(dir / "report.json"));
  EXPECT_EQ(report["pose_reference"], "truth");
  EXPECT_TRUE(report["pose_error"]["used_vs_truth"].contains("rmse_yaw_deg"));
  EXPECT_TRUE(report["room_score"].contains("recall_room_mean"));
}

// The cached oracle of one world must not be taken for another's: two worlds that differ
// only in where the robot may not drive (an OctoMap world's unknown space) get different
// keys, and the same world the same key.
TEST(OracleCacheTest, TheKeyChangesWithWhereTheRobotMayNotDrive) {
  sim::World a = sim::LoadYamlWorld(kSrc + "/data/worlds/office.yaml");
  const SensorOptions sensor;
  const sim::RobotOptions robot;
  const sim::CoverageOptions coverage;
  const sim::OracleOptions oracle;
  const std::string key = OracleKey(a, sensor, robot, coverage, oracle, 1);
  EXPECT_EQ(key, OracleKey(a, sensor, robot, coverage, oracle, 1));
  sim::World b = a;
  b.keep_out.resolution_m = 0.1;
  b.keep_out.width = b.keep_out.height = 4;
  b.keep_out.blocked.assign(16, 0);
  const std::string open_key = OracleKey(b, sensor, robot, coverage, oracle, 1);
  EXPECT_NE(open_key, key);
  b.keep_out.blocked[5] = 1;
  EXPECT_NE(OracleKey(b, sensor, robot, coverage, oracle, 1), open_key);
}

}  // namespace
}  // namespace roomex::app

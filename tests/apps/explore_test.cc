#include "apps/explore.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/config.h"
#include "sim/world.h"
#include "stages/rooms.h"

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
  return a;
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

TEST(ExploreTest, DefaultOfficeWorldEndsDoneAbove95Percent) {
  ExploreArgs a = Args("office.yaml", "explore_office");
  a.figure_per_scan = false;
  std::ostringstream progress;
  const ExploreOutcome o = RunSimulatedExploration(a, progress);
  EXPECT_EQ(o.report.status, "done");
  EXPECT_GE(o.report.explored_area_m2, 0.95 * o.report.reachable_free_area_m2);
  EXPECT_LT(o.report.scans, 120);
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

TEST(ExploreTest, RoomsModeDetectsTheOfficeRoomsOnceEach) {
  ExploreArgs a = Args("office.yaml", "explore_office_rooms");
  a.figure_per_scan = false;
  a.mode = ExploreMode::kRooms;
  std::ostringstream progress;
  const ExploreOutcome o = RunSimulatedExploration(a, progress);
  EXPECT_EQ(o.report.status, "done");
  const sim::World world = sim::LoadYamlWorld(a.world_path);
  ASSERT_GE(world.rooms.size(), 8u);
  // Most rooms are found, each detected room lies in one true room (>= 80% of its area),
  // and no true room is detected twice.
  EXPECT_GE(o.report.rooms.size(), world.rooms.size() / 2) << progress.str();
  std::vector<int> hits(world.rooms.size(), 0);
  for (const Room& r : o.report.rooms) {
    double best = 0;
    int best_k = -1;
    for (std::size_t k = 0; k < world.rooms.size(); ++k) {
      const double inter = IntersectionAreaM2(r.polygon, world.rooms[k].polygon);
      if (inter > best) best = inter, best_k = static_cast<int>(k);
    }
    ASSERT_GE(best_k, 0);
    EXPECT_GE(best, 0.8 * r.area_m2) << "room " << r.id << " straddles true rooms";
    ++hits[best_k];
    EXPECT_GE(r.detected_at_scan, 0);
    EXPECT_NEAR(r.cuboid.max().z(), 2.6, 1e-9);
  }
  for (std::size_t k = 0; k < hits.size(); ++k)
    EXPECT_LE(hits[k], 1) << world.rooms[k].name << " detected twice";
  const auto report = nlohmann::json::parse(std::ifstream(fs::path(a.out_dir) / "report.json"));
  ASSERT_EQ(report["rooms"].size(), o.report.rooms.size());
  EXPECT_TRUE(fs::exists(fs::path(a.out_dir) / "figures" / "rooms.svg"));
}

TEST(ExploreTest, ModesNotBuiltYetSaySo) {
  ExploreArgs a = Args("two_rooms.yaml", "explore_rooms");
  a.mode = ExploreMode::kGlobal3d;
  std::ostringstream progress;
  try {
    RunSimulatedExploration(a, progress);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not built yet"), std::string::npos);
  }
}

}  // namespace
}  // namespace roomex::app

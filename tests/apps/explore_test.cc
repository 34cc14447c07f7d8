#include "apps/explore.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/config.h"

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

TEST(ExploreTest, ModesNotBuiltYetSaySo) {
  ExploreArgs a = Args("two_rooms.yaml", "explore_rooms");
  a.mode = ExploreMode::kRooms;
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

#include "apps/bench_scale.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace roomex::app {
namespace {
namespace fs = std::filesystem;

// The smallest scale benchmark: a generated floor of 2 rooms in rooms mode, in its own
// process: the JSON names the run with its figures and its rooms scored against the
// floor's true rooms, and the plots are written; without --keep-runs the run's folder
// (scans, exports) is gone once its numbers are read.
TEST(BenchScaleTest, ARunOfTheSmallestFloorGivesItsRowAndThePlots) {
  const fs::path out = fs::path(::testing::TempDir()) / "bench_scale_small" / "scale.json";
  fs::remove_all(out.parent_path());
  const std::string src = ROOMEX_SOURCE_DIR;
  std::vector<std::string> args = {"roomex", "bench", "scale", "--rooms", "2", "--modes", "rooms",
                                   "--no-office", "--quiet", "--config",
                                   src + "/configs/default.yaml", "--out", out.string()};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  ASSERT_EQ(BenchScale(static_cast<int>(argv.size()), argv.data()), 0);
  nlohmann::json j;
  std::ifstream(out) >> j;
  ASSERT_EQ(j["runs"].size(), 1u);
  const nlohmann::json& r = j["runs"][0];
  EXPECT_EQ(r["building"], "floor_2");
  EXPECT_EQ(r["status"], "done");
  EXPECT_GT(r["scans"].get<int>(), 0);
  EXPECT_GT(r["decision_ms"]["median"].get<double>(), 0.0);
  EXPECT_TRUE(r["memory_peak_bytes"].contains("dense_model"));
  EXPECT_GT(r["coverage"].get<double>(), 0.0);
  EXPECT_FALSE(r["coverage_vs_scans"]["points"].empty());
  EXPECT_EQ(r["room_score"]["true_rooms"].get<int>(), 4);  // 2 offices, a corridor, the spine
  EXPECT_GT(r["room_score"]["recall_room_mean"].get<double>(), 0.5);
  for (const char* f : {"decision_time.svg", "peak_memory.svg", "coverage_vs_scans.svg"})
    EXPECT_TRUE(fs::exists(out.parent_path() / "scale_figures" / f)) << f;
  EXPECT_FALSE(fs::exists(out.parent_path() / "scale_runs" / "floor_2_rooms"));
}

}  // namespace
}  // namespace roomex::app

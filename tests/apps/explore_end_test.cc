// The exploration's end condition in simulation: a run ends `done` with the reachable
// free area explored, and a frontier the robot cannot reach is named, not looped on.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "apps/explore.h"

namespace roomex::app {
namespace {
namespace fs = std::filesystem;
const std::string kSrc = ROOMEX_SOURCE_DIR;

// Explores `yaml` (a world of sim/world_yaml.cc) in 2D mode, without coverage scoring.
ExploreOutcome Explore(const std::string& name, const std::string& yaml) {
  const fs::path world = fs::path(::testing::TempDir()) / ("end_" + name + ".yaml");
  std::ofstream(world) << yaml;
  ExploreArgs a;
  a.world_path = world.string();
  a.config_path = kSrc + "/configs/default.yaml";
  a.out_dir = (fs::path(::testing::TempDir()) / ("explore_end_" + name)).string();
  fs::remove_all(a.out_dir);
  a.mode = ExploreMode::k2d;
  a.max_scans = 60;
  a.quiet = true;
  a.figure_per_scan = false;
  a.score_coverage = false;
  a.oracle = false;
  a.export_models = false;
  std::ostringstream progress;
  return RunSimulatedExploration(a, progress);
}

nlohmann::json Report(const ExploreOutcome& o) {
  return nlohmann::json::parse(std::ifstream(fs::path(o.run_dir) / "report.json"));
}

// Two rooms, A [0,5]x[0,4] and B [5,9]x[0,4], joined by a door of `door_m` in the wall
// x = 5, centred at y = 2; the robot starts in A; `extra` adds furniture.
std::string TwoRooms(double door_m, const std::string& start, const std::string& extra) {
  std::ostringstream y;
  y << "name: two_rooms_end\nwall_height_m: 2.6\nwall_thickness_m: 0.12\nstart: " << start
    << "\nwalls:\n  - points: [[0, 0], [9, 0], [9, 4], [0, 4]]\n    closed: true\n"
    << "  - points: [[5, 0], [5, 4]]\ndoors:\n  - {center: [5.0, 2.0], width_m: " << door_m
    << "}\n" << extra
    << "rooms:\n  - {name: A, box: [0, 0, 5, 4]}\n  - {name: B, box: [5, 0, 9, 4]}\n";
  return y.str();
}

void ExpectDoneAndExplored(const ExploreOutcome& o, double fraction) {
  EXPECT_EQ(o.report.status, "done");
  EXPECT_LT(o.report.scans, 60) << "ended by its scan limit, not by its end condition";
  EXPECT_GE(o.report.explored_area_m2, fraction * o.report.reachable_free_area_m2)
      << o.report.explored_area_m2 << " of " << o.report.reachable_free_area_m2 << " m^2";
}

TEST(ExplorationEndTest, ABoxedInStartFindsTheWayOutAndExploresEverything) {
  // The robot starts in a pen of wardrobes and chairs (the complaint from real furnished
  // plans): it stands 0.25 m from a wardrobe, inside its own inflation, its first scan
  // sees mostly furniture, and the way out is between two chairs.
  const std::string pen =
      "furniture:\n"
      "  - {type: wardrobe, center: [1.5, 0.9], size: [1.8, 0.5, 2.0]}\n"
      "  - {type: wardrobe, center: [0.7, 2.0], size: [0.5, 1.8, 2.0]}\n"
      "  - {type: wardrobe, center: [1.5, 3.1], size: [1.8, 0.5, 2.0]}\n"
      "  - {type: chair, center: [2.6, 1.5], yaw_deg: 90}\n"
      "  - {type: chair, center: [2.6, 2.6], yaw_deg: 90}\n";
  const ExploreOutcome o = Explore("boxed_in", TwoRooms(1.0, "[1.2, 2.0, 0.0]", pen));
  ExpectDoneAndExplored(o, 0.97);
  EXPECT_GT(o.report.explored_area_m2, 25.0) << "room B was reached";
}

TEST(ExplorationEndTest, FurnitureNarrowingAPassageToJustAboveTheRobotIsPassed) {
  // A wardrobe in the 1.2 m door (y 1.4 to 2.6) leaves 0.75 m between it and the far
  // jamb; the robot is 0.6 m wide. Room B lies beyond.
  const std::string narrow =
      "furniture:\n  - {type: wardrobe, center: [5.45, 1.625], size: [0.6, 0.45, 2.0]}\n";
  const ExploreOutcome o = Explore("narrowed", TwoRooms(1.2, "[2.5, 2.0, 0.0]", narrow));
  ExpectDoneAndExplored(o, 0.97);
  EXPECT_GT(o.report.explored_area_m2, 28.0) << "room B was explored, not only seen";
}

TEST(ExplorationEndTest, AFrontierBehindAGapNarrowerThanTheRobotEndsDoneAndIsNamed) {
  // A 0.4 m gap into room B: the robot (0.6 m) cannot pass. The run ends done with room A
  // explored and says which frontier was left and why.
  const ExploreOutcome o = Explore("gap", TwoRooms(0.4, "[2.5, 2.0, 0.0]", ""));
  ExpectDoneAndExplored(o, 0.97);
  EXPECT_LT(o.report.reachable_free_area_m2, 21.0) << "room B is not reachable";
  const nlohmann::json r = Report(o);
  ASSERT_TRUE(r.contains("frontiers_left"));
  ASSERT_TRUE(r.contains("goals_given_up"));
  // The frontier through the gap is left with a reason, as a frontier or a goal given up.
  const auto& left = r["frontiers_left"];
  const auto& given_up = r["goals_given_up"];
  ASSERT_GE(left.size() + given_up.size(), 1u) << r.dump(1);
  for (const auto& f : left) {
    EXPECT_FALSE(f["why"].get<std::string>().empty());
    EXPECT_GT(f["candidate"][0].get<double>(), 3.5) << "the frontier left is the gap's";
  }
  for (const auto& g : given_up) EXPECT_FALSE(g["why"].get<std::string>().empty());
}

}  // namespace
}  // namespace roomex::app

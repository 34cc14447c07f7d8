#include "io/report/run_folder.h"

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/report/svg.h"
#include "stages/rooms.h"

namespace roomex::io {
namespace {
namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Scan MakeScan(int id) {
  Scan s;
  s.id = id;
  s.T_world_sensor = Eigen::Isometry3d::Identity();
  s.T_world_sensor.rotate(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()));
  s.T_world_sensor.translation() = Eigen::Vector3d(1.5, -2.25, 1.0);
  s.points_sensor.reset(new Cloud);
  for (int i = 0; i < 10; ++i) s.points_sensor->push_back(pcl::PointXYZ(i * 0.5f, 1.0f, -0.25f));
  return s;
}

TEST(RunFolderTest, ScansReadBackWithTheirViewpointAndKittiPose) {
  const fs::path dir = fs::path(::testing::TempDir()) / "run_folder_scans";
  fs::remove_all(dir);
  {
    RunFolder f(dir.string(), "");
    f.WriteScan(MakeScan(0));
    f.WriteScan(MakeScan(1));
  }
  Cloud back;
  ASSERT_EQ(pcl::io::loadPCDFile((dir / "scans" / "scan_000001.pcd").string(), back), 0);
  ASSERT_EQ(back.size(), 10u);
  EXPECT_FLOAT_EQ(back[3].x, 1.5f);
  EXPECT_NEAR(back.sensor_origin_.x(), 1.5, 1e-6);
  EXPECT_NEAR(back.sensor_origin_.y(), -2.25, 1e-6);
  const Eigen::Quaternionf q(Eigen::AngleAxisf(0.7f, Eigen::Vector3f::UnitZ()));
  EXPECT_NEAR(std::abs(back.sensor_orientation_.dot(q)), 1.0, 1e-6);

  std::ifstream poses(dir / "scans" / "poses.txt");
  std::string line;
  int lines = 0;
  while (std::getline(poses, line)) {
    std::istringstream ls(line);
    double v[12];
    for (double& x : v) ASSERT_TRUE(ls >> x);
    EXPECT_NEAR(v[0], std::cos(0.7), 1e-8);
    EXPECT_NEAR(v[1], -std::sin(0.7), 1e-8);
    EXPECT_NEAR(v[3], 1.5, 1e-8);
    EXPECT_NEAR(v[7], -2.25, 1e-8);
    EXPECT_NEAR(v[11], 1.0, 1e-8);
    ++lines;
  }
  EXPECT_EQ(lines, 2);
}

TEST(RunFolderTest, EmptyScanStillGetsItsFile) {
  const fs::path dir = fs::path(::testing::TempDir()) / "run_folder_empty";
  fs::remove_all(dir);
  RunFolder f(dir.string(), "");
  Scan s = MakeScan(4);
  s.points_sensor->clear();
  f.WriteScan(s);
  const std::string text = Slurp(dir / "scans" / "scan_000004.pcd");
  EXPECT_NE(text.find("POINTS 0"), std::string::npos);
  EXPECT_NE(text.find("VIEWPOINT 1.5 -2.25 1"), std::string::npos);
}

TEST(RunFolderTest, DecisionsAndReportAreJson) {
  const fs::path dir = fs::path(::testing::TempDir()) / "run_folder_json";
  fs::remove_all(dir);
  RunFolder f(dir.string(), "");
  Decision d;
  d.kind = Decision::Kind::kGoal;
  d.scan_id = 3;
  d.goal = {1.0, 2.0, 0.5};
  d.jump_edges = {{{{0, 0}, {1, 0}}}};
  Candidate c;
  c.position_world = {1.0, 2.0};
  c.jump_edge = 0;
  c.path_m = 2.0;
  c.distance_term = 15.0;
  c.angle_term = 0.75;
  c.score = 15.75;
  d.nbv2d.candidates = {c};
  d.nbv2d.best = 0;
  d.times_ms = {{"slice", 1.0}};
  f.AppendDecision(d, {0.0, 0.0, 0.0}, "arrived");
  const auto j = nlohmann::json::parse(Slurp(dir / "decisions.jsonl"));
  EXPECT_EQ(j["scan"], 3);
  EXPECT_EQ(j["mode"], "2d");
  EXPECT_EQ(j["decision"], "goal");
  EXPECT_EQ(j["candidates"][0]["distance_term"], 15.0);
  EXPECT_EQ(j["candidates"][0]["angle_term"], 0.75);
  EXPECT_EQ(j["goal"]["y_m"], 2.0);

  RunReport r;
  r.status = "done";
  r.scans = 2;
  r.explored_area_m2 = 30;
  r.reachable_free_area_m2 = 32;
  r.times_per_scan = {{{"slice", 1.0}}, {{"slice", 3.0}}, {{"slice", 2.0}}};
  f.WriteReport(r);
  const auto rep = nlohmann::json::parse(Slurp(dir / "report.json"));
  EXPECT_EQ(rep["status"], "done");
  EXPECT_DOUBLE_EQ(rep["timing_ms"]["slice"]["median"], 2.0);
  EXPECT_DOUBLE_EQ(rep["timing_ms"]["slice"]["max"], 3.0);
  EXPECT_FALSE(fs::exists(dir / "report.json.tmp"));
}

TEST(RunFolderTest, LatestLinkPointsAtTheRun) {
  const fs::path base = fs::path(::testing::TempDir()) / "run_folder_link";
  fs::remove_all(base);
  fs::create_directories(base);
  RunFolder f((base / "r1").string(), (base / "latest").string());
  EXPECT_TRUE(fs::is_symlink(base / "latest"));
  EXPECT_TRUE(fs::exists(base / "latest" / "scans"));
}

TEST(RunFolderTest, UnwritableFolderIsAClearError) {
  try {
    RunFolder f("/proc/roomex_cannot_be_here", "");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/roomex_cannot_be_here"), std::string::npos);
  }
}

TEST(SvgTest, FigureIsAnSvgWithTheJumpEdgesInRed) {
  const fs::path p = fs::path(::testing::TempDir()) / "fig.svg";
  ExplorationFigure fig;
  fig.title = "t";
  fig.explored = {{{{0, 0}, {4, 0}, {4, 3}, {0, 3}}, {}}};
  fig.jump_edges = {{{{4, 0}, {4, 3}}}};
  fig.robot_path = {{1, 1}, {2, 2}};
  fig.scan_positions = {{1, 1}};
  WriteExplorationSvg(p.string(), fig);
  const std::string s = Slurp(p);
  EXPECT_EQ(s.rfind("<svg", 0), 0u);
  EXPECT_NE(s.find("#e01010"), std::string::npos);
  EXPECT_NE(s.find("</svg>"), std::string::npos);
}

// A room merged into another at the end keeps its record in report.json, naming the
// room it joined; the figure draws the merged room once and names its pieces.
TEST(RunFolderTest, AMergedRoomIsReportedWithTheRoomItJoinedAndDrawnAsPartOfIt) {
  const fs::path dir = fs::path(::testing::TempDir()) / "run_folder_merged";
  fs::remove_all(dir);
  RunFolder f(dir.string(), "");
  Room corridor, stretch;
  corridor.id = 2;
  SetRoomPolygon({{0, 0}, {10, 0}, {10, 2}, {0, 2}}, 20.0, &corridor);
  stretch.id = 5;
  SetRoomPolygon({{6, 0}, {10, 0}, {10, 2}, {6, 2}}, 8.0, &stretch);
  stretch.merged_into = 2;
  RunReport r;
  r.status = "done";
  r.rooms = {corridor, stretch};
  f.WriteReport(r);
  const auto rep = nlohmann::json::parse(Slurp(dir / "report.json"));
  ASSERT_EQ(rep["rooms"].size(), 2u);
  EXPECT_FALSE(rep["rooms"][0].contains("merged_into"));
  EXPECT_EQ(rep["rooms"][1]["merged_into"], 2);

  const fs::path p = dir / "rooms.svg";
  ExplorationFigure fig;
  fig.title = "t";
  fig.explored = {{{{0, 0}, {10, 0}, {10, 2}, {0, 2}}, {}}};
  fig.rooms = r.rooms;
  WriteExplorationSvg(p.string(), fig);
  const std::string svg = Slurp(p);
  EXPECT_NE(svg.find(">room 2 + 5<"), std::string::npos);
  EXPECT_EQ(svg.find(">room 5"), std::string::npos) << "the piece is not drawn on its own";
}

}  // namespace
}  // namespace roomex::io

namespace roomex::io {
namespace {

std::filesystem::path FreshClaimDir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / "roomex_claim_test" / name;
  std::filesystem::remove_all(dir);
  return dir;
}

// Two writers of one run folder used to journal the same ids and delete each other's
// files: the second claim is refused while the first holds it, and allowed after.
TEST(RunFolderLockTest, ASecondClaimOfTheSameFolderIsRefusedWhileTheFirstHoldsIt) {
  const std::string dir = FreshClaimDir("twice").string();
  {
    RunFolderLock first(dir);
    try {
      RunFolderLock second(dir);
      FAIL() << "two locks on one run folder";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(dir + ": the run folder is in use by another roomex process"),
                std::string::npos) << what;
      EXPECT_NE(what.find("pid " + std::to_string(::getpid())), std::string::npos) << what;
    }
  }
  RunFolderLock again(dir);  // released with the first
}

TEST(RunFolderLockTest, ANonEmptyFolderIsRefusedUnlessForcedThenCleared) {
  const std::filesystem::path dir = FreshClaimDir("non_empty");
  std::filesystem::create_directories(dir / "scans");
  std::ofstream(dir / "scans" / "scan_000007.pcd") << "stale";
  std::ofstream(dir / "report.json") << "{}";
  try {
    ClaimRunFolder(dir.string(), ExistingRunFolder::kRefuse);
    FAIL() << "a run folder with an older run was reused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("use --force"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "report.json")) << "refusing changes nothing";
  { auto kept = ClaimRunFolder(dir.string(), ExistingRunFolder::kKeep); }
  EXPECT_TRUE(std::filesystem::exists(dir / "report.json"));
  auto lock = ClaimRunFolder(dir.string(), ExistingRunFolder::kOverwrite);
  EXPECT_FALSE(std::filesystem::exists(dir / "scans"));
  EXPECT_FALSE(std::filesystem::exists(dir / "report.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / RunFolderLock::kFileName));
}

}  // namespace
}  // namespace roomex::io

#include "apps/process.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "apps/explore.h"
#include "io/config/config.h"
#include "io/formats/pcd.h"
#include "io/formats/ply.h"
#include "io/formats/poses.h"
#include "sim/scanner.h"
#include "sim/world.h"

namespace roomex::app {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
const std::string kSrc = ROOMEX_SOURCE_DIR;

fs::path Fresh(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / "roomex_process_test" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<json> ReadJsonLines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<json> out;
  for (std::string line; std::getline(in, line);) out.push_back(json::parse(line));
  return out;
}

json ReadJson(const fs::path& p) { return json::parse(std::ifstream(p)); }

ProcessArgs ProcessOf(const fs::path& dir, const fs::path& out) {
  ProcessArgs a;
  a.dir = dir.string();
  a.out_dir = out.string();
  fs::remove_all(out);
  a.config_path = kSrc + "/configs/default.yaml";
  a.figure_per_scan = false;
  a.quiet = true;
  return a;
}

// argv for Main, with stderr captured.
struct Cli {
  int rc = 0;
  std::string err;
};
Cli RunMain(std::vector<std::string> args) {
  args.insert(args.begin(), "roomex");
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  ::testing::internal::CaptureStderr();
  ::testing::internal::CaptureStdout();
  Cli c;
  c.rc = Main(static_cast<int>(argv.size()), argv.data());
  ::testing::internal::GetCapturedStdout();
  c.err = ::testing::internal::GetCapturedStderr();
  return c;
}

void ExpectContains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << text << "' lacks '" << part << "'";
}

// (1) An exploration's own scans/ replayed: the same rooms, the same dense model and,
// up to the first goal the robot could not reach, the same decisions.
TEST(ProcessTest, ReplayOfAnExplorationGivesItsRoomsDenseModelAndDecisions) {
  ExploreArgs e;
  e.world_path = kSrc + "/data/worlds/two_rooms.yaml";
  e.config_path = kSrc + "/configs/default.yaml";
  e.out_dir = Fresh("explored").string();
  e.figure_per_scan = false;
  e.quiet = true;
  e.score_coverage = false;
  std::ostringstream sink;
  const ExploreOutcome explored = RunSimulatedExploration(e, sink);
  ASSERT_GT(explored.report.scans, 2);
  ASSERT_GE(explored.report.rooms.size(), 1u);

  const ProcessArgs p = ProcessOf(e.out_dir, fs::path(::testing::TempDir()) / "roomex_process_test" / "replayed");
  std::ostringstream progress, errors;
  const ProcessOutcome replayed = ProcessSequence(p, progress, errors);
  EXPECT_EQ(errors.str(), "");
  EXPECT_EQ(replayed.ExitCode(), 0);
  EXPECT_EQ(replayed.pose_source, io::PoseSource::kKitti);
  ExpectContains(replayed.pose_note, "auto: kitti: ");
  EXPECT_EQ(replayed.report.scans, explored.report.scans);
  EXPECT_EQ(replayed.report.mode, explored.report.mode);

  // The same rooms.
  ASSERT_EQ(replayed.report.rooms.size(), explored.report.rooms.size());
  for (std::size_t r = 0; r < explored.report.rooms.size(); ++r) {
    const Room& a = explored.report.rooms[r];
    const Room& b = replayed.report.rooms[r];
    EXPECT_EQ(a.detected_at_scan, b.detected_at_scan) << "room " << r;
    ASSERT_EQ(a.polygon.size(), b.polygon.size()) << "room " << r;
    for (std::size_t v = 0; v < a.polygon.size(); ++v)
      EXPECT_LT((a.polygon[v] - b.polygon[v]).norm(), 1e-6) << "room " << r << " vertex " << v;
  }
  // The same dense model: count, and every point, read back from model/dense.pcd.
  EXPECT_EQ(replayed.report.dense_points, explored.report.dense_points);
  const io::PcdScan da = io::ReadPcd((fs::path(e.out_dir) / "model" / "dense.pcd").string());
  const io::PcdScan db = io::ReadPcd((fs::path(p.out_dir) / "model" / "dense.pcd").string());
  ASSERT_EQ(da.points_sensor->size(), explored.report.dense_points);
  ASSERT_EQ(db.points_sensor->size(), da.points_sensor->size());
  double worst_m = 0.0;
  for (std::size_t i = 0; i < da.points_sensor->size(); ++i)
    worst_m = std::max<double>(worst_m, ((*da.points_sensor)[i].getVector3fMap() -
                                         (*db.points_sensor)[i].getVector3fMap()).norm());
  EXPECT_LT(worst_m, 1e-5);
  for (const char* f : {"building.ot", "building.bt", "dense.ply"})
    EXPECT_TRUE(fs::exists(fs::path(p.out_dir) / "model" / f)) << f;

  // The same decisions for every scan before the first goal the robot could not reach
  // (after that the explorer knows of an unreachable goal that a replay never hears of).
  const std::vector<json> dx = ReadJsonLines(fs::path(e.out_dir) / "decisions.jsonl");
  const std::vector<json> dr = ReadJsonLines(fs::path(p.out_dir) / "decisions.jsonl");
  ASSERT_EQ(static_cast<int>(dr.size()), replayed.report.scans);  // one line per scan
  std::map<int, json> settled;  // explore: the last line of each scan
  int first_unreachable = 1 << 30;
  for (const json& j : dx) {
    const std::string outcome = j["outcome"];
    if (outcome.rfind("unreachable", 0) == 0) first_unreachable = std::min<int>(first_unreachable, j["scan"]);
    else settled[j["scan"]] = j;
  }
  int compared = 0;
  for (const json& j : dr) {
    EXPECT_EQ(j["outcome"], "recorded");
    const int scan = j["scan"];
    if (scan >= first_unreachable) break;
    ASSERT_TRUE(settled.count(scan)) << scan;
    const json& x = settled[scan];
    EXPECT_EQ(j["decision"], x["decision"]) << "scan " << scan;
    EXPECT_EQ(j["planner"], x["planner"]) << "scan " << scan;
    EXPECT_EQ(j["room"], x["room"]) << "scan " << scan;
    EXPECT_EQ(j["new_rooms"], x["new_rooms"]) << "scan " << scan;
    EXPECT_EQ(j["rooms_done"], x["rooms_done"]) << "scan " << scan;
    if (x["decision"] == "goal") {
      EXPECT_NEAR(j["goal"]["x_m"].get<double>(), x["goal"]["x_m"].get<double>(), 1e-6) << scan;
      EXPECT_NEAR(j["goal"]["y_m"].get<double>(), x["goal"]["y_m"].get<double>(), 1e-6) << scan;
    }
    // The robot pose of a recorded scan is the scan's own.
    EXPECT_NEAR(j["pose"]["x_m"].get<double>(), x["pose"]["x_m"].get<double>(), 1e-6) << scan;
    EXPECT_NEAR(j["pose"]["y_m"].get<double>(), x["pose"]["y_m"].get<double>(), 1e-6) << scan;
    ++compared;
  }
  EXPECT_GE(compared, 2);
  if (first_unreachable > explored.report.scans) {
    EXPECT_EQ(explored.report.status, "done");
    EXPECT_EQ(replayed.report.status, "done");
  }
  const json report = ReadJson(fs::path(p.out_dir) / "report.json");
  EXPECT_EQ(report["sequence"]["pose_source"], "kitti");
  EXPECT_EQ(report["sequence"]["scans_skipped"], 0);
  EXPECT_EQ(report["scans"], replayed.report.scans);
}

// Three scans of the two-room world from known poses, the third through the door.
struct Recording {
  std::vector<Scan> scans;
  double mount_height_m = 0.0;
};

const Recording& TwoRoomScans() {
  static const Recording r = [] {
    Recording rec;
    const sim::World world = sim::World::LoadAny(kSrc + "/data/worlds/two_rooms.yaml");
    const PipelineOptions o = io::LoadPipelineConfig(kSrc + "/configs/default.yaml");
    rec.mount_height_m = o.sensor.mount_height_m;
    sim::Scanner scanner(world.mesh, o.sensor, 7);
    const Pose2 poses[] = {{3.0, 1.5, 0.3}, {2.1, 2.2, -1.1}, {6.8, 1.6, 2.5}};
    for (int i = 0; i < 3; ++i)
      rec.scans.push_back(scanner.Take(sim::SensorPoseAt(poses[i], o.sensor), i, 10.0 + i));
    return rec;
  }();
  return r;
}

// The robot poses logged in decisions.jsonl and the poses of the scans written to the
// run folder (poses.txt: 9 significant digits), against the expected T_world_sensor.
void ExpectPoses(const fs::path& run, const std::vector<Eigen::Isometry3d>& expected,
                 double tolerance_m, const std::string& what) {
  const std::vector<json> d = ReadJsonLines(run / "decisions.jsonl");
  ASSERT_EQ(d.size(), expected.size()) << what;
  const std::vector<Eigen::Isometry3d> written = io::ReadKittiPoses((run / "scans" / "poses.txt").string());
  ASSERT_EQ(written.size(), expected.size()) << what;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const Eigen::Isometry3d& T = expected[i];
    const double yaw = std::atan2(T.rotation()(1, 0), T.rotation()(0, 0));
    EXPECT_NEAR(d[i]["pose"]["x_m"].get<double>(), T.translation().x(), tolerance_m) << what << i;
    EXPECT_NEAR(d[i]["pose"]["y_m"].get<double>(), T.translation().y(), tolerance_m) << what << i;
    EXPECT_NEAR(d[i]["pose"]["yaw_rad"].get<double>(), yaw, tolerance_m) << what << i;
    EXPECT_LT((written[i].matrix() - T.matrix()).cwiseAbs().maxCoeff(), std::max(tolerance_m, 1e-7))
        << what << i;
  }
}

std::vector<Eigen::Isometry3d> PosesOf(const std::vector<Scan>& scans) {
  std::vector<Eigen::Isometry3d> out;
  for (const Scan& s : scans) out.push_back(s.T_world_sensor);
  return out;
}

// (2) The same recording with its poses in each form the reader knows.
TEST(ProcessTest, EveryPoseFormGivesThePosesItHolds) {
  const Recording& rec = TwoRoomScans();
  const std::vector<Eigen::Isometry3d> truth = PosesOf(rec.scans);
  const fs::path root = Fresh("forms");

  // PCD VIEWPOINTs (binary_compressed), no pose file.
  const fs::path vp = root / "viewpoint";
  fs::create_directories(vp);
  for (const Scan& s : rec.scans)
    io::WritePcd((vp / ("cloud" + std::to_string(s.id) + ".pcd")).string(), *s.points_sensor,
                 s.T_world_sensor, io::PcdDataFormat::kBinaryCompressed);
  // PCDs without a VIEWPOINT and a KITTI poses.txt.
  const fs::path kitti = root / "kitti";
  fs::create_directories(kitti);
  for (const Scan& s : rec.scans)
    io::WritePcd((kitti / ("cloud" + std::to_string(s.id) + ".pcd")).string(), *s.points_sensor,
                 Eigen::Isometry3d::Identity(), io::PcdDataFormat::kBinary);
  io::WriteKittiPoses((kitti / "poses.txt").string(), truth);
  // PLY and a TUM trajectory.
  const fs::path tum = root / "tum";
  fs::create_directories(tum);
  std::vector<io::StampedPose> stamped;
  for (const Scan& s : rec.scans) {
    io::WritePlyBinary((tum / ("cloud" + std::to_string(s.id) + ".ply")).string(), *s.points_sensor);
    stamped.push_back({s.stamp_s, s.T_world_sensor});
  }
  io::WriteTumPoses((tum / "trajectory.txt").string(), stamped);
  // 3DTK: cm, left-handed y up, the world's origin at the first sensor pose. The inverse of
  // io/poses.h: p_uos = 100 P^T p, T_uos = [P^T R P | 100 P^T t].
  const fs::path uos = root / "3dtk";
  fs::create_directories(uos);
  Eigen::Matrix3d P;
  P << 0, 0, 1, -1, 0, 0, 0, 1, 0;
  const Eigen::Isometry3d T0_inv = truth[0].inverse();
  std::vector<Eigen::Isometry3d> uos_truth;  // the poses in the 3DTK world, shifted by the floor
  for (const Scan& s : rec.scans) {
    char name[32];
    std::snprintf(name, sizeof(name), "scan%03d", s.id);
    std::ofstream pts(uos / (std::string(name) + ".3d"));
    pts << std::setprecision(17);
    for (const pcl::PointXYZ& p : *s.points_sensor) {
      const Eigen::Vector3d q = 100.0 * P.transpose() * p.getVector3fMap().cast<double>();
      pts << q.x() << ' ' << q.y() << ' ' << q.z() << " 0.5\n";  // with a reflectance column
    }
    const Eigen::Isometry3d T = T0_inv * s.T_world_sensor;
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M.topLeftCorner<3, 3>() = P.transpose() * T.rotation() * P;
    M.topRightCorner<3, 1>() = 100.0 * P.transpose() * T.translation();
    std::ofstream frames(uos / (std::string(name) + ".frames"));
    frames << std::setprecision(17);
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) frames << M(r, c) << ' ';
    frames << "2\n";
    Eigen::Isometry3d floor_up = T;
    floor_up.translation().z() += rec.mount_height_m;
    uos_truth.push_back(floor_up);
  }

  struct Form {
    fs::path dir;
    io::PoseSource source;
    std::vector<Eigen::Isometry3d> poses;
    double tolerance;
  };
  const Form forms[] = {{kitti, io::PoseSource::kKitti, truth, 1e-12},
                        {vp, io::PoseSource::kViewpoint, truth, 1e-6},  // floats
                        {tum, io::PoseSource::kTum, truth, 1e-9},
                        {uos, io::PoseSource::k3dtk, uos_truth, 1e-9}};
  double area_kitti = -1.0;
  for (const Form& f : forms) {
    const std::string what = std::string(io::ToString(f.source)) + " scan ";
    ProcessArgs a = ProcessOf(f.dir, root / ("out_" + f.dir.filename().string()));
    if (f.source == io::PoseSource::k3dtk) a.floor_z_m = -rec.mount_height_m;
    std::ostringstream progress, errors;
    a.quiet = false;
    const ProcessOutcome o = ProcessSequence(a, progress, errors);
    EXPECT_EQ(errors.str(), "") << what;
    EXPECT_EQ(o.pose_source, f.source) << what;
    ExpectContains(progress.str(), std::string("poses: auto: ") + io::ToString(f.source));
    ExpectContains(progress.str(), "[scan   3/3]");
    EXPECT_EQ(o.report.scans, 3) << what;
    EXPECT_EQ(o.report.status == "done" || o.report.status == "sequence_end", true) << o.report.status;
    ExpectPoses(a.out_dir, f.poses, f.tolerance, what);
    EXPECT_GT(o.report.dense_points, 1000u) << what;
    if (f.source == io::PoseSource::kKitti) area_kitti = o.report.explored_area_m2;
    // The floor offset of the 3DTK world puts the floor at z = 0, so the same rooms'
    // walls are cut: the explored area (in a frame turned by the first yaw) is the same.
    if (f.source != io::PoseSource::kKitti) {
      EXPECT_NEAR(o.report.explored_area_m2, area_kitti, 0.05 * area_kitti) << what;
    }
  }

  // --floor auto on the 3DTK world finds the floor below the first sensor.
  ProcessArgs a = ProcessOf(uos, root / "out_3dtk_auto");
  a.floor_auto = true;
  std::ostringstream progress, errors;
  const ProcessOutcome o = ProcessSequence(a, progress, errors);
  EXPECT_NEAR(o.world_z_offset_m, rec.mount_height_m, 0.02);
  ExpectContains(o.floor_note, "--floor auto: floor at z = ");
  ExpectPoses(a.out_dir, uos_truth, 0.02, "3dtk floor auto ");
  const json report = ReadJson(fs::path(a.out_dir) / "report.json");
  EXPECT_NEAR(report["sequence"]["world_z_offset_m"].get<double>(), rec.mount_height_m, 0.02);
  // Without a floor option the same folder runs as recorded, with a note on the floor.
  ProcessArgs plain = ProcessOf(uos, root / "out_3dtk_plain");
  const ProcessOutcome op = ProcessSequence(plain, progress, errors);
  EXPECT_EQ(op.world_z_offset_m, 0.0);
  ExpectContains(op.floor_note, "looks to be at z = -");
}

// Each mode, and the returns nearer than the sensor's minimum range (the robot's own body
// in a recording) dropped and counted.
TEST(ProcessTest, EveryModeRunsARecordedSequence) {
  const Recording& rec = TwoRoomScans();
  const fs::path dir = Fresh("modes_in");
  for (const Scan& s : rec.scans) {
    Cloud cloud = *s.points_sensor;
    for (int k = 0; k < 40; ++k) cloud.push_back({0.1f, 0.002f * k, -0.2f});  // 0.22 m away
    io::WritePcd((dir / ("s" + std::to_string(s.id) + ".pcd")).string(), cloud,
                 s.T_world_sensor, io::PcdDataFormat::kBinary);
  }
  for (ExploreMode mode : {ExploreMode::k2d, ExploreMode::kRooms, ExploreMode::kGlobal3d}) {
    ProcessArgs a = ProcessOf(dir, Fresh("modes_out") / ToString(mode));
    a.mode = mode;
    a.max_scans = 2;
    std::ostringstream progress, errors;
    const ProcessOutcome o = ProcessSequence(a, progress, errors);
    EXPECT_EQ(o.report.mode, ToString(mode));
    EXPECT_EQ(o.report.scans, 2) << ToString(mode);
    EXPECT_EQ(o.report.status, "max_scans") << ToString(mode);
    EXPECT_GT(o.report.explored_area_m2, 5.0) << ToString(mode);
    const json report = ReadJson(fs::path(a.out_dir) / "report.json");
    EXPECT_EQ(report["mode"], ToString(mode));
    EXPECT_EQ(o.near_returns_dropped, 80u) << ToString(mode);
    EXPECT_EQ(report["sequence"]["near_returns_dropped"], 80);
    EXPECT_EQ(io::ReadPcd((fs::path(a.out_dir) / "scans" / "scan_000000.pcd").string())
                  .points_sensor->size(),
              rec.scans[0].points_sensor->size());
  }
}

// (3) A corrupt PCD in the middle: named on stderr and in the report, skipped; every
// other scan is processed and kept, and the exit code says the input was bad.
// Bounded by design: a KITTI pose a million metres away and one spurious return 2.8 km
// out (which used to grow process to 23.7 GB) are refused and dropped, counted and named.
TEST(ProcessBoundsTest, AFarPoseIsRefusedAndAFarReturnDroppedWithBoundedMemory) {
  const Recording& rec = TwoRoomScans();
  const fs::path dir = Fresh("far_in");
  std::vector<Eigen::Isometry3d> poses = PosesOf(rec.scans);
  for (const Scan& s : rec.scans) {
    Cloud c = *s.points_sensor;
    if (s.id == 0) c.push_back(pcl::PointXYZ(2000.0f, 2000.0f, 0.0f));
    io::WritePcd((dir / ("s" + std::to_string(s.id) + ".pcd")).string(), c,
                 Eigen::Isometry3d::Identity(), io::PcdDataFormat::kBinary);
  }
  poses[1].translation().head<2>() = Vec2(1e6, 1e6);
  io::WriteKittiPoses((dir / "poses.txt").string(), poses);
  ProcessArgs a = ProcessOf(dir, Fresh("far_out"));
  std::ostringstream progress, errors;
  const ProcessOutcome o = ProcessSequence(a, progress, errors);
  ASSERT_EQ(o.report.refused_scans.size(), 1u);
  EXPECT_EQ(o.report.refused_scans[0].id, 1);
  ExpectContains(o.report.refused_scans[0].reason, "grid.max_cells");
  EXPECT_EQ(o.report.far_points_dropped, 1);
  EXPECT_FALSE(fs::exists(fs::path(a.out_dir) / "scans" / "scan_000001.pcd"))
      << "a refused scan is not written into the run folder";
  const json report = ReadJson(fs::path(a.out_dir) / "report.json");
  EXPECT_EQ(report["refused_scans"].size(), 1u);
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  EXPECT_LT(ru.ru_maxrss, 1024L * 1024L) << "peak RSS in KiB";
}

TEST(ProcessBoundsTest, ANonEmptyOutIsRefusedUnlessForced) {
  const Recording& rec = TwoRoomScans();
  const fs::path dir = Fresh("reuse_in");
  for (const Scan& s : rec.scans)
    io::WritePcd((dir / ("s" + std::to_string(s.id) + ".pcd")).string(), *s.points_sensor,
                 Eigen::Isometry3d::Identity(), io::PcdDataFormat::kBinary);
  io::WriteKittiPoses((dir / "poses.txt").string(), PosesOf(rec.scans));
  const fs::path out = Fresh("reuse_out");
  fs::create_directories(out / "scans");
  std::ofstream(out / "scans" / "scan_000099.pcd") << "stale scan of an older, longer run";
  ProcessArgs a = ProcessOf(dir, out);
  fs::create_directories(out / "scans");
  std::ofstream(out / "scans" / "scan_000099.pcd") << "stale scan of an older, longer run";
  std::ostringstream progress, errors;
  EXPECT_THROW(ProcessSequence(a, progress, errors), std::runtime_error);
  EXPECT_TRUE(fs::exists(out / "scans" / "scan_000099.pcd"));
  a.force = true;
  ProcessSequence(a, progress, errors);
  EXPECT_FALSE(fs::exists(out / "scans" / "scan_000099.pcd"));
  EXPECT_TRUE(fs::exists(out / "report.json"));
}

TEST(ProcessTest, CorruptScanInTheMiddleIsNamedSkippedAndTheRestKept) {
  const Recording& rec = TwoRoomScans();
  const fs::path dir = Fresh("corrupt_in");
  for (const Scan& s : rec.scans)
    io::WritePcd((dir / ("s" + std::to_string(s.id) + ".pcd")).string(), *s.points_sensor,
                 Eigen::Isometry3d::Identity(), io::PcdDataFormat::kBinary);
  io::WriteKittiPoses((dir / "poses.txt").string(), PosesOf(rec.scans));
  const fs::path bad = dir / "s1.pcd";
  fs::resize_file(bad, fs::file_size(bad) / 2);  // a truncated body

  ProcessArgs a = ProcessOf(dir, Fresh("corrupt_out"));
  std::ostringstream progress, errors;
  const ProcessOutcome o = ProcessSequence(a, progress, errors);
  EXPECT_EQ(o.ExitCode(), 1);
  ExpectContains(errors.str(), "scan 2/3 skipped: " + bad.string() + ": ");
  ASSERT_EQ(o.skipped.size(), 1u);
  EXPECT_EQ(o.skipped[0].index, 1);
  EXPECT_EQ(o.skipped[0].path, bad.string());
  EXPECT_EQ(o.report.scans, 2);
  // Scans 0 and 2 are in the run folder, with their poses, and in the report.
  EXPECT_TRUE(fs::exists(fs::path(a.out_dir) / "scans" / "scan_000000.pcd"));
  EXPECT_FALSE(fs::exists(fs::path(a.out_dir) / "scans" / "scan_000001.pcd"));
  EXPECT_TRUE(fs::exists(fs::path(a.out_dir) / "scans" / "scan_000002.pcd"));
  ExpectPoses(a.out_dir, {rec.scans[0].T_world_sensor, rec.scans[2].T_world_sensor}, 1e-12,
              "corrupt ");
  const json report = ReadJson(fs::path(a.out_dir) / "report.json");
  EXPECT_EQ(report["sequence"]["scans_skipped"], 1);
  EXPECT_EQ(report["sequence"]["skipped_scans"][0]["path"], bad.string());
  ExpectContains(report["sequence"]["skipped_scans"][0]["error"], bad.string());
  EXPECT_TRUE(fs::exists(fs::path(a.out_dir) / "model" / "dense.pcd"));
  // Through the command line: exit 1, the file named.
  const Cli c = RunMain({"process", dir.string(), "--out", Fresh("corrupt_cli").string(),
                         "--quiet", "--no-scan-figures"});
  EXPECT_EQ(c.rc, 1);
  ExpectContains(c.err, bad.string());

  // With the poses in the PCD headers, a spoilt header is found before the first scan:
  // nothing runs, exit 1, the file named.
  const fs::path vp = Fresh("corrupt_header");
  for (const Scan& s : rec.scans)
    io::WritePcd((vp / ("s" + std::to_string(s.id) + ".pcd")).string(), *s.points_sensor,
                 s.T_world_sensor, io::PcdDataFormat::kBinary);
  std::ofstream(vp / "s1.pcd") << "VERSION 0.7\nFIELDS x y z\n";
  const Cli h = RunMain({"process", vp.string(), "--out", Fresh("corrupt_header_out").string(), "--quiet"});
  EXPECT_EQ(h.rc, 1);
  ExpectContains(h.err, (vp / "s1.pcd").string());
}

// (4) The command line.
TEST(ProcessTest, MisuseIsExitTwoAndAMissingFolderExitOneNamingIt) {
  const fs::path out = Fresh("cli");
  EXPECT_EQ(RunMain({"process"}).rc, 2);
  EXPECT_EQ(RunMain({"process", "x", "--colour", "red"}).rc, 2);
  EXPECT_EQ(RunMain({"process", "x", "--pose-source", "gps"}).rc, 2);
  EXPECT_EQ(RunMain({"process", "x", "--floor", "sideways"}).rc, 2);
  EXPECT_EQ(RunMain({"process", "x", "--floor-z", "low"}).rc, 2);
  EXPECT_EQ(RunMain({"process", "x", "--max-scans", "0"}).rc, 2);
  EXPECT_EQ(RunMain({"process", "x", "--mode", "4d"}).rc, 2);
  EXPECT_EQ(RunMain({"process", "x", "y"}).rc, 2);
  EXPECT_EQ(RunMain({"process", "x", "--out"}).rc, 2);
  EXPECT_EQ(RunMain({"process", "x", "--pose-source", "viewpoint", "--pose-file", "p.txt"}).rc, 2);
  const Cli both = RunMain({"process", "x", "--floor", "auto", "--floor-z", "1"});
  EXPECT_EQ(both.rc, 2);
  ExpectContains(both.err, "--floor auto and --floor-z");

  const std::string missing = (out / "no_such_sequence").string();
  const Cli m = RunMain({"process", missing, "--out", (out / "run").string()});
  EXPECT_EQ(m.rc, 1);
  ExpectContains(m.err, missing);

  // Writing into the folder being read would overwrite its scans: refused.
  const Recording& rec = TwoRoomScans();
  const fs::path seq = Fresh("cli_seq");
  io::WritePcd((seq / "a.pcd").string(), *rec.scans[0].points_sensor, rec.scans[0].T_world_sensor,
               io::PcdDataFormat::kBinary);
  const Cli same = RunMain({"process", seq.string(), "--out", seq.string()});
  EXPECT_EQ(same.rc, 2);
  ExpectContains(same.err, "sequence's own folder");
  EXPECT_FALSE(fs::exists(seq / "decisions.jsonl"));
}

TEST(ProcessTest, FloorIsTheLowestDenseLayerBelowTheSensor) {
  // A floor at z = -1.2 under the sensor, a denser table top at -0.45, a few stray
  // returns far below (a reflection): the floor is the lowest dense layer, not the fullest.
  Scan s;
  s.T_world_sensor = Eigen::Isometry3d::Identity();
  s.points_sensor.reset(new Cloud);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-3.f, 3.f);
  std::normal_distribution<float> noise(0.f, 0.005f);
  for (int i = 0; i < 2000; ++i) s.points_sensor->push_back({u(rng), u(rng), -1.2f + noise(rng)});
  for (int i = 0; i < 3000; ++i) s.points_sensor->push_back({0.3f * u(rng), 0.3f * u(rng), -0.45f + noise(rng)});
  for (int i = 0; i < 10; ++i) s.points_sensor->push_back({u(rng), u(rng), -7.0f + u(rng)});
  for (int i = 0; i < 5000; ++i) s.points_sensor->push_back({u(rng), u(rng), 1.0f + u(rng)});  // walls above
  FloorEstimate f = EstimateFloorZ(s);
  ASSERT_EQ(f.status, FloorStatus::kOk);
  EXPECT_NEAR(f.floor_z_m, -1.2, 0.005);
  EXPECT_GT(f.layer_points, 1500);
  EXPECT_LT(f.layer_high_m - f.floor_z_m, 0.02);  // a flat floor: a thin layer
  EXPECT_LT(f.floor_z_m - f.layer_low_m, 0.02);
  // A floor tilted by 1.5 degrees is a thick layer: its returns 3 m away are 8 cm high.
  Scan tilted = s;
  tilted.points_sensor.reset(new Cloud);
  for (int i = 0; i < 4000; ++i) {
    const float x = u(rng);
    tilted.points_sensor->push_back({x, u(rng), -1.2f + 0.026f * x});
  }
  const FloorEstimate t = EstimateFloorZ(tilted);
  ASSERT_EQ(t.status, FloorStatus::kOk);
  EXPECT_NEAR(t.floor_z_m, -1.2, 0.03);  // within the layer (16 cm thick)
  EXPECT_GT(t.layer_high_m - t.floor_z_m, 0.05);
  // The sensor's pose counts: lifted by 2 m, the floor is 2 m higher.
  s.T_world_sensor.translation().z() = 2.0;
  EXPECT_NEAR(EstimateFloorZ(s).floor_z_m, 0.8, 0.005);
  // Nothing below the sensor, or nothing dense there.
  Scan empty;
  empty.points_sensor.reset(new Cloud);
  empty.points_sensor->push_back({1.f, 0.f, 0.5f});
  EXPECT_EQ(EstimateFloorZ(empty).status, FloorStatus::kNoPointsBelowSensor);
  for (int i = 0; i < 20; ++i) empty.points_sensor->push_back({1.f, 0.f, -1.0f - 0.3f * i});
  EXPECT_EQ(EstimateFloorZ(empty).status, FloorStatus::kNoDenseLayer);
  FloorOptions bad;
  bad.bin_m = 0.0;
  EXPECT_THROW(EstimateFloorZ(s, bad), std::invalid_argument);
}

}  // namespace
}  // namespace roomex::app

namespace roomex::app {
namespace {

// A recording without poses (every VIEWPOINT the identity, like PCL's room scans):
// --register finds the second scan's pose relative to the first by a heading search, and
// the report measures it against the truth given as reference poses.
TEST(ProcessRegisterTest, ScansWithoutPosesAreRegisteredToWithinCentimetres) {
  const Recording& rec = TwoRoomScans();
  const fs::path dir = Fresh("identity_poses");
  std::vector<Eigen::Isometry3d> truth;  // relative to the first scan, as the map will be
  for (int i = 0; i < 2; ++i) {
    const Scan& s = rec.scans[i];
    io::WritePcd((dir / ("s" + std::to_string(i) + ".pcd")).string(), *s.points_sensor,
                 Eigen::Isometry3d::Identity(), io::PcdDataFormat::kBinary);
    truth.push_back(rec.scans[0].T_world_sensor.inverse() * s.T_world_sensor);
  }
  const fs::path truth_file = dir / "truth.kitti";
  io::WriteKittiPoses(truth_file.string(), truth);
  ProcessArgs a = ProcessOf(dir, Fresh("identity_poses_out"));
  a.pose_source = io::PoseSource::kViewpoint;
  a.floor_auto = true;
  a.register_scans = true;
  a.reference_poses = io::PoseSource::kKitti;
  a.reference_pose_file = truth_file.string();
  std::ostringstream out, err;
  const ProcessOutcome o = ProcessSequence(a, out, err);
  EXPECT_NE(o.register_note.find("no odometry"), std::string::npos) << o.register_note;
  ASSERT_EQ(o.report.registration_status.count("registered"), 1u);
  const TrajectoryError& used = o.report.pose_errors.at("used_vs_kitti");
  const TrajectoryError& reported = o.report.pose_errors.at("reported_vs_kitti");
  EXPECT_GT(reported.max_m, 0.5);      // the identity is far from the truth
  EXPECT_GT(reported.max_rot_deg, 40.0);
  EXPECT_LT(used.max_m, 0.03);
  EXPECT_LT(used.max_rot_deg, 0.5);
  // The median distance of the scan to the map falls with the fit.
  ASSERT_EQ(o.report.registration_distances_m.size(), 1u);
  EXPECT_LT(o.report.registration_distances_m[0].second,
            0.25 * o.report.registration_distances_m[0].first);
  const fs::path run = a.out_dir;
  EXPECT_TRUE(fs::exists(run / "figures" / "poses.svg"));
  EXPECT_EQ(io::ReadKittiPoses((run / "model" / "poses_registered.txt").string()).size(), 2u);
  const json report = ReadJson(run / "report.json");
  EXPECT_TRUE(report["pose_error"].contains("used_vs_kitti"));
  EXPECT_EQ(report["registration"]["scans"]["registered"], 1);
}

TEST(ProcessRegisterTest, TheReferencePosesMustCoverTheSequence) {
  const Recording& rec = TwoRoomScans();
  const fs::path dir = Fresh("short_reference");
  for (int i = 0; i < 2; ++i)
    io::WritePcd((dir / ("s" + std::to_string(i) + ".pcd")).string(), *rec.scans[i].points_sensor,
                 rec.scans[i].T_world_sensor, io::PcdDataFormat::kBinary);
  const fs::path truth_file = dir / "truth.kitti";
  io::WriteKittiPoses(truth_file.string(), {rec.scans[0].T_world_sensor});
  ProcessArgs a = ProcessOf(dir, Fresh("short_reference_out"));
  a.pose_source = io::PoseSource::kViewpoint;
  a.reference_poses = io::PoseSource::kKitti;
  a.reference_pose_file = truth_file.string();
  std::ostringstream out, err;
  try {
    ProcessSequence(a, out, err);
    FAIL() << "a reference of 1 pose for 2 scans was taken";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("truth.kitti"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace roomex::app

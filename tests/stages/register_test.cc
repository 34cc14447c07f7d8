#include "stages/register.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/stages/synthetic.h"

namespace roomex {
namespace {

// An 8 x 6 m room with furniture that breaks its symmetry, and a second room far away.
test::BoxWorld FurnishedRoom() {
  test::BoxWorld w;
  w.room = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(8, 6, 2.6));
  w.solids = {
      Eigen::AlignedBox3d(Eigen::Vector3d(0, 4.5, 0), Eigen::Vector3d(1.2, 6, 2.0)),      // wardrobe
      Eigen::AlignedBox3d(Eigen::Vector3d(5, 1, 0), Eigen::Vector3d(6.6, 1.8, 0.75)),     // table
      Eigen::AlignedBox3d(Eigen::Vector3d(3.4, 3.8, 0), Eigen::Vector3d(3.8, 4.2, 2.6)),  // column
      Eigen::AlignedBox3d(Eigen::Vector3d(7.2, 3, 0), Eigen::Vector3d(8, 5.5, 1.1)),      // shelf
  };
  return w;
}

SensorOptions Sensor() {
  SensorOptions s;
  s.azimuth_step_deg = 1.0;
  s.elevation_step_deg = 2.0;
  return s;
}

Eigen::Isometry3d PoseAt(double x, double y, double yaw_rad, double z = 1.0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(Eigen::Vector3d(x, y, z));
  T.rotate(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
  return T;
}

// A scan taken at `T_true` (its points in the sensor frame), reported at `T_reported`.
Scan ScanAt(const test::BoxWorld& w, const Eigen::Isometry3d& T_true,
            const Eigen::Isometry3d& T_reported, int id) {
  const Scan aligned = test::BoxWorldScan(w, T_true.translation().head<2>(), Sensor(), id);
  Scan s = aligned;
  s.points_sensor = std::make_shared<Cloud>();
  const Eigen::Matrix3f R_inv = T_true.linear().transpose().cast<float>();
  for (const pcl::PointXYZ& p : *aligned.points_sensor) {
    pcl::PointXYZ q;
    q.getVector3fMap() = R_inv * p.getVector3fMap();
    s.points_sensor->push_back(q);
  }
  s.T_world_sensor = T_reported;
  return s;
}

double YawOf(const Eigen::Isometry3d& T) { return std::atan2(T.linear()(1, 0), T.linear()(0, 0)); }

RegisterOptions On() {
  RegisterOptions o;
  o.enabled = true;
  return o;
}

// The fit of a scan taken at `T_true` and reported at `T_reported`, after a first scan
// at `T_first` (exact) started the map.
RegisterResult FitAfterOneScan(const test::BoxWorld& w, const RegisterOptions& o,
                               const Eigen::Isometry3d& T_first, const Eigen::Isometry3d& T_true,
                               const Eigen::Isometry3d& T_reported) {
  Registration reg(o);
  reg.Run(ScanAt(w, T_first, T_first, 0));
  return reg.Run(ScanAt(w, T_true, T_reported, 1));
}

TEST(RegistrationTest, DisabledKeepsTheReportedPose) {
  Registration reg;  // enabled = false by default
  const Eigen::Isometry3d T = PoseAt(2, 2, 0.3);
  const RegisterResult r = reg.Run(ScanAt(FurnishedRoom(), T, PoseAt(2.5, 2, 0.4), 0));
  EXPECT_EQ(r.status, RegisterResult::Status::kDisabled);
  EXPECT_TRUE(r.T_world_sensor.isApprox(PoseAt(2.5, 2, 0.4)));
}

TEST(RegistrationTest, RecoversTheTruePoseFromAReportedPoseThatIsOffByThirtyCentimetresAndFiveDegrees) {
  for (RegisterOptions::Method method :
       {RegisterOptions::Method::kGicp, RegisterOptions::Method::kNdt,
        RegisterOptions::Method::kPointToPlane}) {
    SCOPED_TRACE(static_cast<int>(method));
    RegisterOptions o = On();
    o.method = method;
    Registration reg(o);
    const test::BoxWorld w = FurnishedRoom();
    const RegisterResult first = reg.Run(ScanAt(w, PoseAt(2, 2, 0.0), PoseAt(2, 2, 0.0), 0));
    EXPECT_EQ(first.status, RegisterResult::Status::kFirstScan);
    const Eigen::Isometry3d T_true = PoseAt(4.5, 3.0, 0.6);
    const Eigen::Isometry3d T_reported = PoseAt(4.8, 2.9, 0.6 + 5 * kDegToRad);
    const RegisterResult r = reg.Run(ScanAt(w, T_true, T_reported, 1));
    ASSERT_EQ(r.status, RegisterResult::Status::kRegistered) << r.note;
    EXPECT_LT((r.T_world_sensor.translation() - T_true.translation()).norm(), 0.01);
    EXPECT_LT(std::abs(YawOf(r.T_world_sensor) - YawOf(T_true)), 0.1 * kDegToRad);
    EXPECT_GT(r.overlap, 0.8);
    EXPECT_GT(r.correction_m, 0.25);  // it moved the pose, by about the error
  }
}

TEST(RegistrationTest, TheNextScanIsSeededWithTheCorrectionTheLastOneNeeded) {
  Registration reg(On());
  const test::BoxWorld w = FurnishedRoom();
  // Odometry that is off by a constant 0.25 m in x from the second scan on.
  const Eigen::Isometry3d offset = PoseAt(0.25, 0, 0, 0);
  reg.Run(ScanAt(w, PoseAt(2, 2, 0), PoseAt(2, 2, 0), 0));
  const RegisterResult second = reg.Run(ScanAt(w, PoseAt(3, 2, 0), offset * PoseAt(3, 2, 0), 1));
  ASSERT_EQ(second.status, RegisterResult::Status::kRegistered) << second.note;
  const Eigen::Isometry3d T_true = PoseAt(4, 3, 0.2);
  const RegisterResult third = reg.Run(ScanAt(w, T_true, offset * T_true, 2));
  ASSERT_EQ(third.status, RegisterResult::Status::kRegistered) << third.note;
  // The seed already holds the correction: the third fit had (almost) nothing to do.
  EXPECT_LT((third.T_world_seed.translation() - T_true.translation()).norm(), 0.03);
  EXPECT_LT(third.correction_m, 0.03);
}

// A scan that came without points (a scanner's glitch) keeps the seed, which carries the
// correction the last fit found, not the bare odometry 0.25 m off.
TEST(RegistrationTest, AScanWithoutPointsKeepsTheCorrectedSeed) {
  Registration reg(On());
  const test::BoxWorld w = FurnishedRoom();
  const Eigen::Isometry3d offset = PoseAt(0.25, 0, 0, 0);
  reg.Run(ScanAt(w, PoseAt(2, 2, 0), PoseAt(2, 2, 0), 0));
  ASSERT_EQ(reg.Run(ScanAt(w, PoseAt(3, 2, 0), offset * PoseAt(3, 2, 0), 1)).status,
            RegisterResult::Status::kRegistered);
  const Eigen::Isometry3d T_true = PoseAt(4, 3, 0.2);
  Scan empty = ScanAt(w, T_true, offset * T_true, 2);
  empty.points_sensor.reset();
  const RegisterResult r = reg.Run(empty);
  EXPECT_EQ(r.status, RegisterResult::Status::kTooFewPoints) << r.note;
  EXPECT_LT((r.T_world_sensor.translation() - T_true.translation()).norm(), 0.03);
}

TEST(RegistrationTest, AFitThatJumpsFartherThanTheOdometryCanExplainFallsBackToTheSeed) {
  RegisterOptions o = On();
  o.max_jump_m = 0.05;
  o.max_jump_per_m = 0.0;
  Registration reg(o);
  const test::BoxWorld w = FurnishedRoom();
  reg.Run(ScanAt(w, PoseAt(2, 2, 0), PoseAt(2, 2, 0), 0));
  const int map_points = reg.map_points();
  const Eigen::Isometry3d T_reported = PoseAt(4.3, 3, 0.3);
  const RegisterResult r = reg.Run(ScanAt(w, PoseAt(4, 3, 0.3), T_reported, 1));
  EXPECT_EQ(r.status, RegisterResult::Status::kJump);
  EXPECT_EQ(reg.map_points(), map_points);  // its uncertain pose stays out of the map
  EXPECT_TRUE(r.T_world_sensor.isApprox(T_reported, 1e-9));
  EXPECT_NE(r.note.find("more than"), std::string::npos) << r.note;
  EXPECT_TRUE(reg.correction().isApprox(Eigen::Isometry3d::Identity()));  // nothing learnt
}

// Two scans in a row cannot be fitted (too few points: a scanner blocked for a moment)
// while the odometry gains 0.2 m of error per 1.5 m step; the third scan's seed is then
// 0.6 m off, more than one step's driving explains (0.45 m) but within what the three
// steps since the last fitted scan explain (0.79 m).
TEST(RegistrationTest, TheJumpBoundCoversTheDrivingSinceTheLastFittedScan) {
  const test::BoxWorld w = FurnishedRoom();
  const Eigen::Isometry3d T_true[4] = {PoseAt(2, 2, 0), PoseAt(3.5, 2, 0), PoseAt(5, 2, 0),
                                       PoseAt(5, 3.5, 0)};
  const Eigen::Isometry3d T_reported[4] = {PoseAt(2, 2, 0), PoseAt(3.7, 2, 0), PoseAt(5.4, 2, 0),
                                           PoseAt(5.6, 3.5, 0)};
  Registration reg(On());
  ASSERT_EQ(reg.Run(ScanAt(w, T_true[0], T_reported[0], 0)).status, RegisterResult::Status::kFirstScan);
  for (int i = 1; i <= 2; ++i) {
    Scan blinded = ScanAt(w, T_true[i], T_reported[i], i);
    blinded.points_sensor->resize(10);
    ASSERT_EQ(reg.Run(blinded).status, RegisterResult::Status::kTooFewPoints);
  }
  const RegisterResult r = reg.Run(ScanAt(w, T_true[3], T_reported[3], 3));
  ASSERT_EQ(r.status, RegisterResult::Status::kRegistered) << r.note;
  EXPECT_LT((r.T_world_sensor.translation() - T_true[3].translation()).norm(), 0.03);
}

// After a fitted scan the bound starts again: 3 m driven to a scan that is fitted, then
// 1 m more with 0.5 m of error, more than that one metre explains (0.4 m); counted from
// the first scan (0.7 m) it would pass.
TEST(RegistrationTest, AFittedScanStartsTheJumpBoundAfresh) {
  const test::BoxWorld w = FurnishedRoom();
  Registration reg(On());
  reg.Run(ScanAt(w, PoseAt(2, 2, 0), PoseAt(2, 2, 0), 0));
  ASSERT_EQ(reg.Run(ScanAt(w, PoseAt(5, 2, 0), PoseAt(5, 2, 0), 1)).status,
            RegisterResult::Status::kRegistered);
  const RegisterResult r = reg.Run(ScanAt(w, PoseAt(5.5, 2, 0), PoseAt(6, 2, 0), 2));
  EXPECT_EQ(r.status, RegisterResult::Status::kJump) << r.note;
}

// The robot went round a corner to a spot 1 m from where it scanned last: 4 m of path and
// 3 rad of turns, over which its heading drifted 8.6 degrees. The poses alone show 1 m
// and no turn (4 degrees allowed); the path the odometry integrated explains it.
TEST(RegistrationTest, TheJumpBoundCoversThePathTheOdometryIntegrated) {
  const test::BoxWorld w = FurnishedRoom();
  const Eigen::Isometry3d T_true = PoseAt(3, 2, 0.15), T_reported = PoseAt(3, 2, 0);
  auto fit = [&](double driven_m, double turned_rad) {
    Registration reg(On());
    reg.Run(ScanAt(w, PoseAt(2, 2, 0), PoseAt(2, 2, 0), 0));
    Scan s = ScanAt(w, T_true, T_reported, 1);
    s.odometry_driven_m = driven_m;
    s.odometry_turned_rad = turned_rad;
    return reg.Run(s);
  };
  const RegisterResult by_poses = fit(std::numeric_limits<double>::quiet_NaN(),
                                      std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(by_poses.status, RegisterResult::Status::kJump) << by_poses.note;
  const RegisterResult by_path = fit(4.0, 3.0);
  ASSERT_EQ(by_path.status, RegisterResult::Status::kRegistered) << by_path.note;
  EXPECT_LT(std::abs(std::remainder(YawOf(by_path.T_world_sensor) - 0.15, 2 * kPi)), 0.3 * kDegToRad);
}

// Turning in place, a base's heading error grows with the angle turned, not with a
// distance: after a half turn the odometry may be 6 degrees off, which the bound for
// 0 m of driving alone (2.9 degrees) would refuse as a jump.
TEST(RegistrationTest, AHeadingErrorAfterAHalfTurnInPlaceIsWithinWhatTheOdometryCanExplain) {
  const test::BoxWorld w = FurnishedRoom();
  const Eigen::Isometry3d T_true = PoseAt(3, 2.5, kPi + 6 * kDegToRad);
  const Eigen::Isometry3d T_reported = PoseAt(3, 2.5, kPi);
  auto second_fit = [&](double per_rad) {
    RegisterOptions o = On();
    o.max_jump_rad_per_rad = per_rad;
    return FitAfterOneScan(w, o, PoseAt(3, 2.5, 0), T_true, T_reported);
  };
  const RegisterResult by_distance_only = second_fit(0.0);
  EXPECT_EQ(by_distance_only.status, RegisterResult::Status::kJump) << by_distance_only.note;
  EXPECT_NE(by_distance_only.note.find("180 deg of turning"), std::string::npos)
      << by_distance_only.note;
  const RegisterResult r = second_fit(RegisterOptions{}.max_jump_rad_per_rad);
  ASSERT_EQ(r.status, RegisterResult::Status::kRegistered) << r.note;
  EXPECT_LT(std::abs(std::remainder(YawOf(r.T_world_sensor) - YawOf(T_true), 2 * kPi)),
            0.2 * kDegToRad);
}

TEST(RegistrationTest, AScanOfSomewhereTheMapHasNotSeenFallsBackToTheSeed) {
  Registration reg(On());
  test::BoxWorld a = FurnishedRoom();
  reg.Run(ScanAt(a, PoseAt(2, 2, 0), PoseAt(2, 2, 0), 0));
  // Reported inside the first room, but taken in a room of a different shape.
  test::BoxWorld b;
  b.room = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(3, 12, 4.0));
  const Eigen::Isometry3d T_reported = PoseAt(2.2, 2.1, 0.05);
  const RegisterResult r = reg.Run(ScanAt(b, PoseAt(1.5, 6, 0), T_reported, 1));
  EXPECT_FALSE(r.accepted());
  EXPECT_TRUE(r.status == RegisterResult::Status::kLowOverlap ||
              r.status == RegisterResult::Status::kPoorFit ||
              r.status == RegisterResult::Status::kJump)
      << ToString(r.status);
  EXPECT_TRUE(r.T_world_sensor.isApprox(T_reported, 1e-9));
}

TEST(RegistrationTest, WithoutOdometryAHeadingSearchFindsAScanTurnedByAHundredDegrees) {
  RegisterOptions o = On();
  o.odometry = false;
  Registration reg(o);
  const test::BoxWorld w = FurnishedRoom();
  reg.Run(ScanAt(w, PoseAt(3, 2.5, 0), PoseAt(0, 0, 0), 0));  // the map's frame is its own
  const Eigen::Isometry3d T_true = PoseAt(3.6, 2.8, 100 * kDegToRad);
  // Every pose reported as the identity: the second scan is seeded by the first.
  const RegisterResult r = reg.Run(ScanAt(w, T_true, PoseAt(0, 0, 0), 1));
  ASSERT_EQ(r.status, RegisterResult::Status::kRegistered) << r.note;
  // Relative to the first scan (the map's origin at (3, 2.5)).
  EXPECT_LT((r.T_world_sensor.translation().head<2>() - Vec2(0.6, 0.3)).norm(), 0.03);
  EXPECT_LT(std::abs(std::remainder(YawOf(r.T_world_sensor) - 100 * kDegToRad, 2 * kPi)),
            0.5 * kDegToRad);

  // With one seed only, the same fit starts 100 degrees off and does not find it.
  o.yaw_seeds = 1;
  Registration single(o);
  single.Run(ScanAt(w, PoseAt(3, 2.5, 0), PoseAt(0, 0, 0), 0));
  const RegisterResult s = single.Run(ScanAt(w, T_true, PoseAt(0, 0, 0), 1));
  EXPECT_FALSE(s.accepted() &&
               std::abs(std::remainder(YawOf(s.T_world_sensor) - 100 * kDegToRad, 2 * kPi)) <
                   0.5 * kDegToRad);
}

// Room A, x in [0, 5], and room B, x in [5.12, length_m], both 6 m deep, behind a
// 0.12 m wall with a 0.9 m door (y in [2.6, 3.5]); a wardrobe in room A.
test::BoxWorld TwoRoomsWithADoor(double length_m) {
  test::BoxWorld w;
  w.room = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(length_m, 6, 2.6));
  w.solids = {
      Eigen::AlignedBox3d(Eigen::Vector3d(5, 0, 0), Eigen::Vector3d(5.12, 2.6, 2.6)),
      Eigen::AlignedBox3d(Eigen::Vector3d(5, 3.5, 0), Eigen::Vector3d(5.12, 6, 2.6)),
      Eigen::AlignedBox3d(Eigen::Vector3d(5, 2.6, 2.1), Eigen::Vector3d(5.12, 3.5, 2.6)),  // lintel
      Eigen::AlignedBox3d(Eigen::Vector3d(1, 4.5, 0), Eigen::Vector3d(2.2, 6, 2.0)),       // wardrobe
  };
  return w;
}

// Two rooms behind a 0.12 m wall with a door: the first scan maps room A, the second is
// taken in room B at its true pose. Room B's face of the wall lies 0.12 m from room A's;
// a map that did not know which side a surface was seen from would pull the scan onto it.
TEST(RegistrationTest, AScanFromTheNextRoomIsNotPulledOntoTheFarFaceOfTheWallBetween) {
  const test::BoxWorld w = TwoRoomsWithADoor(10.0);
  Registration reg(On());
  reg.Run(ScanAt(w, PoseAt(2.5, 3.0, 0), PoseAt(2.5, 3.0, 0), 0));
  // Reported 8 cm and 2 degrees off, so that keeping the reported pose fails too.
  const Eigen::Isometry3d T_true = PoseAt(5.6, 3.05, 0.1);
  const RegisterResult r = reg.Run(ScanAt(w, T_true, PoseAt(5.6, 3.13, 0.1 + 2 * kDegToRad), 1));
  ASSERT_EQ(r.status, RegisterResult::Status::kRegistered) << r.note;
  EXPECT_LT((r.T_world_sensor.translation() - T_true.translation()).norm(), 0.03)
      << (r.T_world_sensor.translation() - T_true.translation()).transpose() << " overlap "
      << r.overlap << " map " << r.map_points;
}

// The robot has driven through the door into room B: the local map holds room A (and
// the door), the scan mostly room B, and the reported pose is 8 cm and 1 degree off.
// The coarse stage's wide pairs match room B's walls to room A's and turn the scan by
// 90 degrees, which the jump check refuses; fitted again from the same seed with near
// pairs alone, the scan lands within a centimetre of its true pose.
TEST(RegistrationTest, AFitTheCoarseStageTurnsAwayIsFittedAgainWithoutIt) {
  test::BoxWorld w = TwoRoomsWithADoor(12.0);
  w.solids.push_back(Eigen::AlignedBox3d(Eigen::Vector3d(9, 0.5, 0),
                                         Eigen::Vector3d(10.5, 1.5, 1.8)));  // in room B
  const Eigen::Isometry3d T_true = PoseAt(6.0, 3.0, 0.05);
  const Eigen::Isometry3d T_reported = PoseAt(6.06, 3.05, 0.05 + 1 * kDegToRad);
  auto second_fit = [&](bool near_retry) {
    RegisterOptions o = On();
    o.near_retry = near_retry;
    return FitAfterOneScan(w, o, PoseAt(2.5, 3.0, 0), T_true, T_reported);
  };
  const RegisterResult refused = second_fit(false);
  EXPECT_EQ(refused.status, RegisterResult::Status::kJump) << refused.note;
  EXPECT_TRUE(refused.T_world_sensor.isApprox(T_reported, 1e-9));

  const RegisterResult r = second_fit(true);
  ASSERT_EQ(r.status, RegisterResult::Status::kRegistered) << r.note;
  EXPECT_LT((r.T_world_sensor.translation() - T_true.translation()).norm(), 0.01);
  EXPECT_LT(std::abs(YawOf(r.T_world_sensor) - YawOf(T_true)), 0.2 * kDegToRad);
  EXPECT_NE(r.note.find("without the coarse stage"), std::string::npos) << r.note;
}

// A local map thinned to 1,000 points leaves point-to-plane steps with too few pairs, or
// a singular system (PCL's estimate was not finite and the next step aborted the
// process): every method still gives a finite pose.
TEST(RegistrationTest, TheLocalMapStaysWithinItsLimitAndEveryMethodGivesAFinitePoseOnIt) {
  for (RegisterOptions::Method method :
       {RegisterOptions::Method::kGicp, RegisterOptions::Method::kNdt,
        RegisterOptions::Method::kPointToPlane}) {
    RegisterOptions o = On();
    o.method = method;
    o.map_max_points = 1000;
    Registration reg(o);
    const test::BoxWorld w = FurnishedRoom();
    for (int i = 0; i < 4; ++i) {
      const Eigen::Isometry3d T = PoseAt(2 + i, 2 + 0.5 * i, 0.1 * i);
      const RegisterResult r = reg.Run(ScanAt(w, T, T, i));
      EXPECT_TRUE(r.T_world_sensor.matrix().allFinite()) << ToString(method);
      EXPECT_LE(reg.map_points(), 1000);
    }
    EXPECT_GT(reg.map_points(), 500);
  }
}

TEST(RegisterOptionsTest, OutOfRangeValuesAreRefusedByName) {
  auto refused_as = [](const RegisterOptions& o) {
    try {
      o.Validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  RegisterOptions o;
  o.voxel_m = 0.0;
  EXPECT_NE(refused_as(o).find("register.voxel_m"), std::string::npos);
  o = RegisterOptions();
  o.map_max_points = 1 << 30;
  EXPECT_NE(refused_as(o).find("register.map_max_points"), std::string::npos);
  o = RegisterOptions();
  o.near_overlap_slack = 1.5;
  EXPECT_NE(refused_as(o).find("register.near_overlap_slack"), std::string::npos);
}

TEST(TrajectoryErrorTest, GivesTheRmsAndLargestErrorInPositionAndHeading) {
  const std::vector<Eigen::Isometry3d> truth = {PoseAt(0, 0, 0), PoseAt(1, 0, 0), PoseAt(2, 0, 0)};
  const std::vector<Eigen::Isometry3d> est = {PoseAt(0, 0, 0), PoseAt(1, 0.3, 0),
                                              PoseAt(2, 0.4, 2 * kDegToRad)};
  const TrajectoryError e = ComputeTrajectoryError(est, truth);
  EXPECT_EQ(e.poses, 3);
  EXPECT_NEAR(e.rmse_m, std::sqrt((0.09 + 0.16) / 3), 1e-9);
  EXPECT_NEAR(e.max_m, 0.4, 1e-9);
  EXPECT_NEAR(e.max_yaw_deg, 2.0, 1e-9);
  EXPECT_NEAR(e.rmse_yaw_deg, std::sqrt(4.0 / 3), 1e-9);
  EXPECT_NEAR(e.max_rot_deg, 2.0, 1e-9);
}

}  // namespace
}  // namespace roomex

// Registration on the office world, on the path the robot drove there with odometry drift
// (explore --drift 1 --drift-seed 3 --register on): a scan at the west end of the
// corridor, after a 21 m drive, whose coarse fit slid 1.1 m along the corridor.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "sim/scanner.h"
#include "sim/world.h"
#include "stages/register.h"

namespace roomex::sim {
namespace {

std::string WorldPath(const std::string& file) {
  return std::string(ROOMEX_SOURCE_DIR) + "/data/worlds/" + file;
}

// The first 37 scans enter the map at their true poses (their fits hold them there); the
// 38th is reported where the odometry put it, 0.31 m off. Its coarse-to-fine fit fixes
// the pose across the corridor but moves it 1.1 m along it, 0.92 m from the truth, and
// overlaps the map about as well (67% against 66%) as the near-to-fine fit, which lands
// within a centimetre (measured with prefer_near_fit off: 0.917 m). The odometry decides
// for the near one.
TEST(RegistrationOnTheOfficeTest, AScanAtACorridorsEndIsNotSlidAlongItByTheCoarseStage) {
  const World world = World::LoadAny(WorldPath("office.yaml"));
  const SensorOptions sensor;
  Scanner scanner(world.mesh, sensor, 1);
  const Pose2 path[] = {
      {14.0, 9.0, 0.0},       {15.931, 6.918, -0.7858}, {16.015, 3.154, -1.5486},
      {14.1, 4.901, 0.0013},  {15.305, 1.101, 0.0012},  {17.144, 11.447, 0.6645},
      {15.096, 15.101, 0.0},  {13.898, 11.699, 0.0},    {18.296, 16.103, 0.0},
      {13.296, 15.699, 0.0},  {19.836, 8.613, -0.2441}, {21.932, 8.644, 0.0143},
      {23.391, 11.276, 0.7018}, {20.703, 13.702, 0.0},  {20.3, 11.102, 0.0},
      {23.704, 13.898, 0.0},  {20.572, 16.254, 2.4683}, {19.766, 16.696, 2.6411},
      {23.706, 16.295, 0.0},  {18.461, 6.989, -2.659},  {21.3, 4.099, 0.0},
      {26.9, 4.097, 0.0},     {18.898, 1.701, 0.0},     {24.301, 3.499, 0.0},
      {27.701, 6.097, 0.0},   {27.899, 1.897, 0.0},     {23.3, 6.499, 0.0},
      {22.299, 1.3, 0.0},     {18.5, 4.102, 0.0},       {26.101, 6.497, 0.0},
      {28.495, 9.392, 0.7154}, {28.849, 9.635, 0.6019}, {28.203, 10.69, 0.6959},
      {29.099, 14.016, 1.3076}, {26.702, 15.697, 0.0},  {26.7, 12.096, 0.0},
      {28.903, 16.895, 0.0}};
  RegisterOptions o;
  o.enabled = true;
  Registration reg(o);
  int id = 0;
  for (const Pose2& p : path) reg.Run(scanner.Take(SensorPoseAt(p, sensor), id++, 0.0));

  const Eigen::Isometry3d T_true = SensorPoseAt({9.455, 9.602, -3.1403}, sensor);
  Scan scan = scanner.Take(T_true, id, 0.0);
  scan.T_world_sensor = SensorPoseAt({9.2517, 9.8302, 3.14067}, sensor);
  scan.odometry_driven_m = 21.0;
  const RegisterResult r = reg.Run(scan);
  ASSERT_EQ(r.status, RegisterResult::Status::kRegistered) << r.note;
  EXPECT_LT((r.T_world_sensor.translation() - T_true.translation()).norm(), 0.05)
      << r.T_world_sensor.translation().transpose() << " " << r.note;
  EXPECT_NE(r.note.find("nearer the seed"), std::string::npos) << r.note;
}

}  // namespace
}  // namespace roomex::sim

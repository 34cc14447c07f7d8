#include "stages/slice.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/stages/synthetic.h"

namespace roomex {
namespace {

TEST(SliceTest, RectangleRoomProfileMatchesGeometry) {
  const test::Walls room = test::RectangleRoom(6, 4);
  test::ScanSpec spec;
  spec.origin = {2.0, 1.5};
  const Scan scan = test::SyntheticScan(room, spec);
  const SliceResult r = Slice(SliceOptions{}).Run(scan);
  ASSERT_EQ(r.status, StageStatus::kOk);
  ASSERT_EQ(r.scanner_band.size(), 720);
  EXPECT_EQ(r.scanner_band.ValidCount(), 720);
  for (int k = 0; k < 720; ++k) {
    const double expected = test::CastRay2d(room, spec.origin, r.scanner_band.AngleRad(k));
    // Directions are bins 0.5 deg wide: the bin's return may come from anywhere inside it.
    EXPECT_NEAR(r.scanner_band.range_m[k], expected, 0.004 * expected + 1e-6) << "direction " << k;
  }
  EXPECT_EQ(r.scanner_band.origin_world, spec.origin);
}

TEST(SliceTest, HighBandSeesOnlyWallsAboveTwoMetres) {
  const test::Walls room = test::RectangleRoom(6, 4);
  test::ScanSpec spec;
  spec.origin = {3.0, 2.0};
  spec.elevations_deg = {0.0, 20.0};  // the 20 deg beam is at 2-2.3 m 2.75-3.57 m away
  const SliceResult r = Slice(SliceOptions{}).Run(test::SyntheticScan(room, spec));
  const int valid = r.room_band.ValidCount();
  EXPECT_GT(valid, 100);
  EXPECT_LT(valid, 720);
  for (int k = 0; k < r.room_band.size(); ++k) {
    if (!r.room_band.Valid(k)) continue;
    const Vec2 p = r.room_band.PointWorld(k);
    const double d = std::min({p.x(), 6 - p.x(), p.y(), 4 - p.y()});
    EXPECT_LT(std::abs(d), 0.02) << "room-band return off the walls at " << p.transpose();
  }
}

TEST(SliceTest, ObstacleBandHasTheLowPoints) {
  const test::Walls room = test::RectangleRoom(6, 4);
  test::ScanSpec spec;
  spec.origin = {3.0, 2.0};
  const SliceResult r = Slice(SliceOptions{}).Run(test::SyntheticScan(room, spec));
  EXPECT_FALSE(r.obstacles_world.empty());
}

TEST(SliceTest, NanOnlyScanIsANoOp) {
  Scan scan;
  scan.points_sensor.reset(new Cloud);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 50; ++i) scan.points_sensor->push_back(pcl::PointXYZ(nan, 1.0f, nan));
  scan.points_sensor->push_back(pcl::PointXYZ(std::numeric_limits<float>::infinity(), 0, 0));
  const SliceResult r = Slice(SliceOptions{}).Run(scan);
  EXPECT_EQ(r.status, StageStatus::kEmptyInput);
  EXPECT_EQ(r.dropped_nonfinite, 51);
  EXPECT_EQ(r.scanner_band.ValidCount(), 0);
}

TEST(SliceTest, EmptyAndMissingCloudsAreNoOps) {
  Scan scan;
  EXPECT_EQ(Slice(SliceOptions{}).Run(scan).status, StageStatus::kEmptyInput);
  scan.points_sensor.reset(new Cloud);
  EXPECT_EQ(Slice(SliceOptions{}).Run(scan).status, StageStatus::kEmptyInput);
}

TEST(SliceTest, RejectsBadOptions) {
  SliceOptions o;
  o.num_directions = 2;
  EXPECT_THROW(Slice{o}, std::invalid_argument);
  o = SliceOptions{};
  o.room_band_max_m = 1.0;
  EXPECT_THROW(Slice{o}, std::invalid_argument);
}

}  // namespace
}  // namespace roomex

#include "sim/odometry.h"

#include <gtest/gtest.h>

#include <cmath>

namespace roomex::sim {
namespace {

// A straight drive of `length_m` along x from the origin, cut into `pieces`.
std::vector<Vec2> Straight(double length_m, int pieces) {
  std::vector<Vec2> path;
  for (int i = 0; i <= pieces; ++i) path.emplace_back(length_m * i / pieces, 0.0);
  return path;
}

Pose2 Follow(const OdometryOptions& o, double length_m, int pieces) {
  Odometry odo(o, Pose2{0, 0, 0});
  odo.Follow(Pose2{0, 0, 0}, Straight(length_m, pieces), Pose2{length_m, 0, 0});
  return odo.reported();
}

TEST(OdometryTest, WithoutDriftItReportsTheTruePose) {
  Odometry odo(OdometryOptions::None(), Pose2{1, 2, 0.5});
  const std::vector<Vec2> path = {{1, 2}, {4, 2}, {4, 6}};
  odo.Follow(Pose2{1, 2, 0.5}, path, Pose2{4, 6, 3.0});
  EXPECT_NEAR(odo.reported().x_m, 4, 1e-9);
  EXPECT_NEAR(odo.reported().y_m, 6, 1e-9);
  EXPECT_NEAR(odo.reported().yaw_rad, 3.0, 1e-9);
  EXPECT_NEAR(odo.driven_m(), 7.0, 1e-9);
  EXPECT_FALSE(OdometryOptions::None().Drifts());
}

TEST(OdometryTest, TheSameSeedGivesTheSameErrorAndAnotherSeedAnother) {
  OdometryOptions o;
  const Pose2 a = Follow(o, 20, 10), b = Follow(o, 20, 10);
  EXPECT_EQ(a.x_m, b.x_m);
  EXPECT_EQ(a.yaw_rad, b.yaw_rad);
  o.seed = 2;
  const Pose2 c = Follow(o, 20, 10);
  EXPECT_NE(a.x_m, c.x_m);
}

// Over many seeds: the along-track error's spread grows as the square root of the
// distance, does not depend on how the path is cut, and the heading drifts by the bias.
TEST(OdometryTest, ErrorGrowsWithTheSquareRootOfTheDistanceHoweverThePathIsCut) {
  OdometryOptions o;
  o.yaw_sigma_rad_per_sqrt_m = 0.0;  // the along-track error alone
  o.yaw_bias_rad_per_m = 0.0;
  auto spread = [&](double length_m, int pieces) {
    double sum2 = 0.0;
    const int n = 2000;
    for (int s = 1; s <= n; ++s) {
      o.seed = s;
      const double e = Follow(o, length_m, pieces).x_m - length_m;
      sum2 += e * e;
    }
    return std::sqrt(sum2 / n);
  };
  const double at_10 = spread(10, 1), at_40 = spread(40, 1), at_40_cut = spread(40, 40);
  EXPECT_NEAR(at_10, 0.02 * std::sqrt(10.0), 0.1 * 0.02 * std::sqrt(10.0));
  EXPECT_NEAR(at_40 / at_10, 2.0, 0.2);
  EXPECT_NEAR(at_40_cut / at_40, 1.0, 0.1);

  OdometryOptions biased = OdometryOptions::None();
  biased.yaw_bias_rad_per_m = 0.002;
  EXPECT_NEAR(Follow(biased, 50, 25).yaw_rad, 0.1, 1e-9);
}

TEST(OdometryTest, TurningOnTheSpotAddsHeadingErrorButNoDistance) {
  OdometryOptions o = OdometryOptions::None();
  o.yaw_sigma_rad_per_sqrt_rad = 0.05;
  Odometry odo(o, Pose2{0, 0, 0});
  odo.Follow(Pose2{0, 0, 0}, {}, Pose2{0, 0, 1.5});
  EXPECT_EQ(odo.reported().x_m, 0.0);
  EXPECT_NEAR(odo.reported().yaw_rad, 1.5, 0.3);
  EXPECT_NE(odo.reported().yaw_rad, 1.5);
  EXPECT_NEAR(odo.turned_rad(), 1.5, 1e-12);
}

TEST(OdometryOptionsTest, NegativeErrorsAreRefusedByName) {
  OdometryOptions o;
  o.trans_sigma_m_per_sqrt_m = -0.1;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace roomex::sim

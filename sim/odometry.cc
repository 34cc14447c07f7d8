#include "sim/odometry.h"

#include <cmath>

namespace roomex::sim {
namespace {

double WrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

}  // namespace

void OdometryOptions::Validate() const {
  RequireOption(trans_sigma_m_per_sqrt_m >= 0 && trans_sigma_m_per_sqrt_m <= 1,
                "odometry.trans_sigma_m_per_sqrt_m", "must be in [0, 1]");
  RequireOption(yaw_sigma_rad_per_sqrt_m >= 0 && yaw_sigma_rad_per_sqrt_m <= 1,
                "odometry.yaw_sigma_rad_per_sqrt_m", "must be in [0, 1]");
  RequireOption(yaw_sigma_rad_per_sqrt_rad >= 0 && yaw_sigma_rad_per_sqrt_rad <= 1,
                "odometry.yaw_sigma_rad_per_sqrt_rad", "must be in [0, 1]");
  RequireOption(std::abs(yaw_bias_rad_per_m) <= 0.1, "odometry.yaw_bias_rad_per_m",
                "must be in [-0.1, 0.1]");
}

Odometry::Odometry(const OdometryOptions& options, const Pose2& start)
    : options_(options), reported_(start), rng_(options.seed) {
  options_.Validate();
}

void Odometry::Turn(double angle_rad) {
  const double a = std::abs(angle_rad);
  turned_rad_ += a;
  reported_.yaw_rad =
      WrapAngle(reported_.yaw_rad + angle_rad +
                options_.yaw_sigma_rad_per_sqrt_rad * std::sqrt(a) * normal_(rng_));
}

void Odometry::Drive(double length_m) {
  if (!(length_m > 0)) return;
  driven_m_ += length_m;
  // The heading error of this stretch, half before and half after it moves the position.
  const double yaw_error = options_.yaw_bias_rad_per_m * length_m +
                           options_.yaw_sigma_rad_per_sqrt_m * std::sqrt(length_m) * normal_(rng_);
  reported_.yaw_rad = WrapAngle(reported_.yaw_rad + 0.5 * yaw_error);
  const double measured_m =
      length_m + options_.trans_sigma_m_per_sqrt_m * std::sqrt(length_m) * normal_(rng_);
  reported_.x_m += measured_m * std::cos(reported_.yaw_rad);
  reported_.y_m += measured_m * std::sin(reported_.yaw_rad);
  reported_.yaw_rad = WrapAngle(reported_.yaw_rad + 0.5 * yaw_error);
}

void Odometry::Follow(const Pose2& from, const std::vector<Vec2>& path_world, const Pose2& to) {
  double heading = from.yaw_rad;
  Vec2 at = from.xy();
  for (const Vec2& next : path_world) {
    const Vec2 d = next - at;
    const double length = d.norm();
    if (length < 1e-9) continue;
    const double segment_heading = std::atan2(d.y(), d.x());
    Turn(WrapAngle(segment_heading - heading));
    Drive(length);
    heading = segment_heading;
    at = next;
  }
  Turn(WrapAngle(to.yaw_rad - heading));
}

}  // namespace roomex::sim

// Simulated wheel odometry: the pose a robot reports when it integrates its own motion.
// Each motion (a turn on the spot, a straight drive) adds a random error whose variance
// grows with the distance driven and the angle turned (a random walk, so the error does not
// depend on how a path is cut into pieces), plus a systematic heading bias per metre (wheel
// diameters that differ). Scans are taken at the true pose; the pipeline sees this one.
#pragma once

#include <random>
#include <vector>

#include "stages/types.h"

namespace roomex::sim {

struct OdometryOptions {
  // Defaults of a typical indoor differential-drive base (about 2% of the distance and
  // half a degree per metre, one standard deviation); all zero: no drift.
  double trans_sigma_m_per_sqrt_m = 0.02;    // along-track error, m per sqrt(m driven)
  double yaw_sigma_rad_per_sqrt_m = 0.008;   // heading error, rad per sqrt(m driven)
  double yaw_sigma_rad_per_sqrt_rad = 0.02;  // heading error, rad per sqrt(rad turned)
  double yaw_bias_rad_per_m = 0.002;         // systematic heading error, rad per m driven
  unsigned seed = 1;
  bool Drifts() const {
    return trans_sigma_m_per_sqrt_m > 0 || yaw_sigma_rad_per_sqrt_m > 0 ||
           yaw_sigma_rad_per_sqrt_rad > 0 || yaw_bias_rad_per_m != 0;
  }
  // No drift at all (the reported pose is the true one).
  static OdometryOptions None() { return {0.0, 0.0, 0.0, 0.0, 1}; }
  void Validate() const;  // throws std::invalid_argument naming the field
};

class Odometry {
 public:
  Odometry(const OdometryOptions& options, const Pose2& start);
  // The robot went from `from` along `path_world` (its first point at `from`) and ended
  // at `to` (its final heading included): the motion, as the wheels measured it, is added
  // to the reported pose.
  void Follow(const Pose2& from, const std::vector<Vec2>& path_world, const Pose2& to);
  const Pose2& reported() const { return reported_; }
  double driven_m() const { return driven_m_; }
  double turned_rad() const { return turned_rad_; }

 private:
  void Turn(double angle_rad);
  void Drive(double length_m);
  OdometryOptions options_;
  Pose2 reported_;
  double driven_m_ = 0.0;
  double turned_rad_ = 0.0;
  std::mt19937 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace roomex::sim

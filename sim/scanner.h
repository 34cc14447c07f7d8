// A simulated 3D scanner: casts the sensor's rays against the world mesh with Embree
// and returns the hits, with seeded Gaussian range noise, in the sensor frame.
#pragma once

#include <memory>
#include <random>

#include "sim/world.h"
#include "stages/sensor.h"
#include "stages/types.h"

namespace roomex::sim {

class Scanner {
 public:
  Scanner(const TriangleMesh& mesh, const SensorOptions& sensor, unsigned seed);
  ~Scanner();
  Scanner(const Scanner&) = delete;
  Scanner& operator=(const Scanner&) = delete;

  // One scan from `T_world_sensor`; rays with no hit within range give no point.
  Scan Take(const Eigen::Isometry3d& T_world_sensor, int id, double stamp_s);
  // Ray directions in the sensor frame (unit vectors), in the order they are cast.
  const std::vector<Eigen::Vector3f>& directions() const { return directions_; }
  // Distance to the first hit along a world ray, or infinity.
  double CastM(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double max_m) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  SensorOptions sensor_;
  std::vector<Eigen::Vector3f> directions_;
  std::mt19937 rng_;
};

// The sensor pose for a robot standing at `pose`.
Eigen::Isometry3d SensorPoseAt(const Pose2& pose, const SensorOptions& sensor);

}  // namespace roomex::sim

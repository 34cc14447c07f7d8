#include "stages/types.h"

#include <cmath>
#include <stdexcept>

namespace roomex {

Pose2 RobotPoseOf(const Eigen::Isometry3d& T_world_sensor) {
  const Eigen::Matrix3d R = T_world_sensor.rotation();
  const Eigen::Vector3d t = T_world_sensor.translation();
  return Pose2{t.x(), t.y(), std::atan2(R(1, 0), R(0, 0))};
}

void RequireOption(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument(field + ": " + what);
}

}  // namespace roomex

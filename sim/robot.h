// A simulated robot: drives to a goal along a collision-free path in the true world
// (obstacles between the floor and its height, and the world's keep-out area, inflated by
// its radius).
#pragma once

#include <vector>

#include "sim/world.h"
#include "stages/grid.h"
#include "stages/plan.h"

namespace roomex::sim {

struct RobotOptions {
  double radius_m = 0.3;       // body radius
  double height_m = 1.5;       // body height: obstacles below this block it
  double clearance_m = 0.05;   // floor clearance: obstacles below this are ignored
  double resolution_m = 0.05;  // collision grid cell
  void Validate() const;
};

class Robot {
 public:
  Robot(const World& world, const RobotOptions& options);
  enum class MoveStatus { kArrived, kUnreachable };
  struct MoveResult {
    MoveStatus status = MoveStatus::kUnreachable;
    std::vector<Vec2> path_world;
    double length_m = 0.0;
    PlanStatus plan_status = PlanStatus::kNoPath;
  };
  // Drives to `goal` if a collision-free path exists; otherwise stays where it is.
  MoveResult DriveTo(const Vec2& goal);
  // Turns on the spot (a 3D goal's heading, for sensors that see less than 360 deg).
  void TurnTo(double yaw_rad) { pose_.yaw_rad = yaw_rad; }
  const Pose2& pose() const { return pose_; }
  double path_length_m() const { return path_length_m_; }
  const std::vector<Vec2>& trajectory() const { return trajectory_; }
  const OccupancyGrid& collision_grid() const { return grid_; }

 private:
  RobotOptions options_;
  OccupancyGrid grid_;
  Pose2 pose_;
  double path_length_m_ = 0.0;
  std::vector<Vec2> trajectory_;
};

}  // namespace roomex::sim

#include "sim/robot.h"

#include <algorithm>

#include <cmath>
#include <stdexcept>
#include <string>

#include "sim/ground_truth.h"

namespace roomex::sim {

void RobotOptions::Validate() const {
  auto req = [](bool ok, const char* f, const char* w) {
    if (!ok) throw std::invalid_argument(std::string("robot.") + f + ": " + w);
  };
  req(radius_m > 0.0 && radius_m < 5.0, "radius_m", "must be in (0, 5)");
  req(height_m > clearance_m, "height_m", "must be > clearance_m");
  req(clearance_m >= 0.0, "clearance_m", "must be >= 0");
  req(resolution_m >= 0.005 && resolution_m <= 0.5, "resolution_m", "must be in [0.005, 0.5]");
}

namespace {
GridOptions CollisionGridOptions(const RobotOptions& o) {
  o.Validate();
  GridOptions g;
  g.resolution_m = o.resolution_m;
  g.max_cells = 2e8;  // a raster of the true world, bounded by the world's own budget
  g.robot_radius_m = o.radius_m;
  g.margin_m = 1.0;
  g.clearance_tolerance_m = 0.0;  // the true world is exact: the full radius is kept
  g.clearance_cap_m = std::max(g.clearance_cap_m, o.radius_m + 2.0 * o.resolution_m);
  return g;
}
}  // namespace

Robot::Robot(const World& world, const RobotOptions& options)
    : options_(options),
      grid_(RasterizeBand(world.mesh, options.clearance_m, options.height_m,
                          CollisionGridOptions(options))),
      pose_(world.start) {
  // Space the world's map does not know to be free is an obstacle to the robot (it is
  // inflated by the radius like one): it neither drives there nor counts it as reachable.
  if (!world.keep_out.empty()) {
    for (int iy = 0; iy < grid_.height(); ++iy)
      for (int ix = 0; ix < grid_.width(); ++ix)
        if (world.keep_out.Blocked(grid_.ToWorld({ix, iy})))
          grid_.SetFlag({ix, iy}, OccupancyGrid::kOccupied);
  }
  grid_.UpdateTraversable(/*require_explored=*/false);
  trajectory_.push_back(pose_.xy());
}

Robot::MoveResult Robot::DriveTo(const Vec2& goal) {
  MoveResult r;
  PlanOptions po;
  po.start_snap_m = 0.5;
  const PlanResult plan = PlanPath(grid_, pose_.xy(), goal, po);
  r.plan_status = plan.status;
  if (plan.status != PlanStatus::kOk) return r;
  r.status = MoveStatus::kArrived;
  r.path_world = plan.path_world;
  r.length_m = plan.length_m;
  path_length_m_ += plan.length_m;
  if (plan.path_world.size() >= 2) {
    const Vec2 d = plan.path_world.back() - plan.path_world[plan.path_world.size() - 2];
    pose_.yaw_rad = std::atan2(d.y(), d.x());
  }
  pose_.x_m = goal.x();
  pose_.y_m = goal.y();
  trajectory_.insert(trajectory_.end(), plan.path_world.begin() + 1, plan.path_world.end());
  return r;
}

}  // namespace roomex::sim

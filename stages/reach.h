// Reachability of a 3D candidate (paper section 4, DESIGN.md "reach"): the robot's body
// standing at a position must not collide with the room map, where unseen space counts
// as blocked. The body is a cylinder or a box; the check is FCL against an octree.
#pragma once

#include <memory>

#include "stages/types.h"
#include "stages/voxel.h"

namespace roomex {

struct BodyOptions {
  enum class Shape { kCylinder, kBox };
  Shape shape = Shape::kCylinder;  // the robot's collision body
  double radius_m = 0.3;           // cylinder radius
  double length_m = 0.6;           // box extent along the robot's heading
  double width_m = 0.5;            // box extent across the heading
  double height_m = 1.1;           // top of the body above the floor
  double floor_clearance_m = 0.25; // bottom of the body above the floor (floor voxels)
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("shape", shape);
    v("radius_m", radius_m);
    v("length_m", length_m);
    v("width_m", width_m);
    v("height_m", height_m);
    v("floor_clearance_m", floor_clearance_m);
  }
  void Validate() const;           // throws std::invalid_argument naming the field
};
inline std::vector<EnumChoice<BodyOptions::Shape>> EnumChoices(BodyOptions::Shape) {
  return {{"cylinder", BodyOptions::Shape::kCylinder}, {"box", BodyOptions::Shape::kBox}};
}

class BodyCheck {
 public:
  // Snapshot of `model`: occupied and unseen voxels between the body's bottom and top
  // are obstacles; space outside the cuboid is not (the caller keeps candidates inside).
  BodyCheck(const VoxelModel& model, const BodyOptions& options);
  ~BodyCheck();
  BodyCheck(const BodyCheck&) = delete;
  BodyCheck& operator=(const BodyCheck&) = delete;

  // True if the body standing at `xy_world` with heading `yaw_rad` touches no obstacle.
  bool Free(const Vec2& xy_world, double yaw_rad = 0.0) const;
  int obstacle_voxels() const { return obstacle_voxels_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int obstacle_voxels_ = 0;
};

}  // namespace roomex

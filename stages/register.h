// Scan registration: each new scan's pose refined against a local map of the scans
// registered before it (PCL GICP, NDT or point-to-plane ICP), before it enters the other
// stages. The seed is the reported pose (odometry) carried by the correction the last
// accepted fit needed, so that drift is not re-learnt on every scan. A fit is checked:
// too little overlap with the map, a poor residual or a jump larger than the odometry can
// explain falls back to the seed, and the result says why.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "stages/types.h"

namespace roomex {

struct RegisterOptions {
  enum class Method {
    kGicp,          // generalized ICP (plane-to-plane), PCL's GeneralizedIterativeClosestPoint
    kNdt,           // normal distributions transform, PCL's NormalDistributionsTransform
    kPointToPlane,  // ICP with the point-to-plane error, PCL's IterativeClosestPointWithNormals
  };
  bool enabled = false;              // off: every scan keeps its reported pose
  // Point-to-plane against the local map's own normals: measured against GICP on the
  // office with drift (two seeds: 0.036 / 0.029 m RMSE where GICP gave 0.017 / 0.466 m,
  // with a 2 m jump) and on 3DTK (0.37 deg from the .frames where GICP gave 0.54).
  Method method = Method::kPointToPlane;
  // The reported poses come from odometry. False: they carry no motion (a recording whose
  // poses are all the identity); each scan is then seeded by the last registered pose,
  // searched over yaw_seeds headings, and no jump bound applies.
  bool odometry = true;
  double voxel_m = 0.1;              // scan and local map are downsampled to this edge
  double map_radius_m = 25.0;        // the local map: points within this of the seed
  int map_max_points = 300000;       // the local map's limit; the farthest voxels go first
  double max_correspondence_m = 0.6; // pairs farther apart are ignored by the fit
  // The fit runs coarse to fine: pairs up to coarse_factor times max_correspondence_m
  // (a seed that far off is pulled in), then max_correspondence_m, then
  // fine_correspondence_m.
  double fine_correspondence_m = 0.1;
  double coarse_factor = 2.5;
  // A fit that fails the checks below is tried once more from the seed without the
  // coarse stage (its wide pairs can match a wall to the next one); that fit is used if
  // it passes. On the office with drift (seed 1) this took the used poses' RMSE from
  // 0.036 to 0.005 m, and a path on which 17 fits were refused in a row (0.59 m) to
  // 0.005 m.
  bool near_retry = true;
  // With odometry, a fit that passes but moves the seed farther than max_jump_m is also
  // set against the near-to-fine fit from the seed (prefer_near_fit); that one is used
  // where it passes, lies nearer to the seed by more than inlier_m and its overlap is at
  // most near_overlap_slack below (a corridor aliases along its length). On the office
  // with drift, seed 3: used poses' RMSE 0.632 -> 0.026 m (a scan at a corridor's end had
  // slid 1.1 m along it); seed 1 unchanged (0.005 m).
  bool prefer_near_fit = true;
  double near_overlap_slack = 0.03;
  int max_iterations = 50;           // of the fit
  double ndt_resolution_m = 1.0;     // NDT cell edge
  // The fit is accepted when, after it, at least min_overlap of the scan's points have a
  // map point within inlier_m and their RMS distance is at most max_rmse_m. Both maps are
  // thinned to voxel_m, so even a perfect fit leaves distances of about half a voxel: the
  // overlap is the sharp test, the RMS a coarse one.
  double inlier_m = 0.2;
  double min_overlap = 0.15;
  double max_rmse_m = 0.12;
  // With odometry, the correction on top of the seed may be at most max_jump_m plus
  // max_jump_per_m for each metre driven since the last scan whose fit was used (the
  // seed carries the odometry's error since then; a metre of the path the odometry
  // integrated, Scan::odometry_driven_m, where the scan has it), and max_jump_rad plus
  // max_jump_rad_per_m per metre and max_jump_rad_per_rad per radian turned: what the
  // odometry's error can explain (a base's heading error grows with its turning as well
  // as its driving).
  double max_jump_m = 0.3;
  double max_jump_per_m = 0.1;
  double max_jump_rad = 0.05;
  double max_jump_rad_per_m = 0.02;
  double max_jump_rad_per_rad = 0.035;
  int yaw_seeds = 12;                // headings tried when odometry is false
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("enabled", enabled);
    v("method", method);
    v("odometry", odometry);
    v("voxel_m", voxel_m);
    v("map_radius_m", map_radius_m);
    v("map_max_points", map_max_points);
    v("max_correspondence_m", max_correspondence_m);
    v("fine_correspondence_m", fine_correspondence_m);
    v("coarse_factor", coarse_factor);
    v("near_retry", near_retry);
    v("prefer_near_fit", prefer_near_fit);
    v("near_overlap_slack", near_overlap_slack);
    v("max_iterations", max_iterations);
    v("ndt_resolution_m", ndt_resolution_m);
    v("inlier_m", inlier_m);
    v("min_overlap", min_overlap);
    v("max_rmse_m", max_rmse_m);
    v("max_jump_m", max_jump_m);
    v("max_jump_per_m", max_jump_per_m);
    v("max_jump_rad", max_jump_rad);
    v("max_jump_rad_per_m", max_jump_rad_per_m);
    v("max_jump_rad_per_rad", max_jump_rad_per_rad);
    v("yaw_seeds", yaw_seeds);
  }
  void Validate() const;  // throws std::invalid_argument naming the field
};
inline std::vector<EnumChoice<RegisterOptions::Method>> EnumChoices(RegisterOptions::Method) {
  return {{"gicp", RegisterOptions::Method::kGicp},
          {"ndt", RegisterOptions::Method::kNdt},
          {"point_to_plane", RegisterOptions::Method::kPointToPlane}};
}
const char* ToString(RegisterOptions::Method m);  // its config name

struct RegisterResult {
  enum class Status {
    kDisabled,          // registration is off: the reported pose
    kFirstScan,         // nothing mapped yet: the seed starts the map
    kRegistered,        // the fit was accepted
    kNotConverged,      // the fit did not converge: the seed
    kLowOverlap,        // too few scan points near the map after the fit: the seed
    kPoorFit,           // their RMS distance too large: the seed
    kJump,              // a correction larger than the odometry can explain: the seed
    kTooFewPoints,      // the scan has too few points to fit: the seed
  };
  Status status = Status::kDisabled;
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();  // the pose used
  Eigen::Isometry3d T_world_seed = Eigen::Isometry3d::Identity();    // what the fit began at
  double overlap = 0.0;        // share of scan points within inlier_m of the map, after the fit
  double rmse_m = 0.0;         // their RMS distance
  // The median distance from the scan's points to their nearest map point, at the seed
  // and at the pose used: how well the scan lies on the map before and after.
  double median_distance_seed_m = 0.0;
  double median_distance_m = 0.0;
  double correction_m = 0.0;   // |translation| of the fit's change to the seed
  double correction_rad = 0.0; // its rotation angle
  int map_points = 0;          // local map points the scan was fitted to
  std::string note;            // why a fit was not used, in words
  bool accepted() const { return status == Status::kRegistered; }
};
const char* ToString(RegisterResult::Status s);

// How far a trajectory lies from a reference one, pose by pose in the same world frame
// (the absolute trajectory error, without re-aligning the two).
struct TrajectoryError {
  int poses = 0;
  double rmse_m = 0.0, max_m = 0.0;             // translation
  double rmse_yaw_deg = 0.0, max_yaw_deg = 0.0; // heading about the world's z
  double rmse_rot_deg = 0.0, max_rot_deg = 0.0; // whole rotation angle
};
// Over the first min(estimate, reference) poses.
TrajectoryError ComputeTrajectoryError(const std::vector<Eigen::Isometry3d>& estimate,
                                       const std::vector<Eigen::Isometry3d>& reference);

class Registration {
 public:
  explicit Registration(const RegisterOptions& options = {});
  ~Registration();
  Registration(Registration&&) noexcept;
  Registration& operator=(Registration&&) noexcept;

  // The pose `scan` should enter the map with (scan.T_world_sensor is its reported pose),
  // and the scan's points added to the local map at that pose.
  // A scan whose fit is not used keeps its seed and stays out of the local map.
  RegisterResult Run(const Scan& scan);
  // The correction the last accepted fit found: T_world_sensor = correction * reported.
  const Eigen::Isometry3d& correction() const { return T_correction_; }
  int map_points() const;
  std::size_t MemoryBytes() const;

 private:
  struct LocalMap;
  RegisterOptions options_;
  std::unique_ptr<LocalMap> map_;
  Eigen::Isometry3d T_correction_ = Eigen::Isometry3d::Identity();
  bool have_last_ = false;
  Eigen::Isometry3d T_last_reported_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_last_used_ = Eigen::Isometry3d::Identity();
  // Driven and turned (by the reported poses, step by step) since the last scan whose pose
  // the map fixed: the seed carries the odometry's error over all of it.
  double driven_since_fix_m_ = 0.0;
  double turned_since_fix_rad_ = 0.0;
};

}  // namespace roomex

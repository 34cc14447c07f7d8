#include "stages/register.h"

#include <pcl/common/io.h>
#include <pcl/features/normal_3d.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/ndt.h>
#include <pcl/registration/transformation_estimation_point_to_plane_lls.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

namespace roomex {
namespace {

// A voxel key of 21 bits per axis (+-2^20 voxels about the origin: +-100 km at 0.1 m);
// points beyond it have no key and are skipped.
constexpr std::int64_t kKeyHalf = 1 << 20;
bool VoxelKey(const Eigen::Vector3d& p, double voxel_m, std::uint64_t* key) {
  const Eigen::Vector3d v = (p / voxel_m).array().floor();
  if (!v.allFinite() || v.cwiseAbs().maxCoeff() >= kKeyHalf) return false;
  const auto x = static_cast<std::uint64_t>(static_cast<std::int64_t>(v.x()) + kKeyHalf);
  const auto y = static_cast<std::uint64_t>(static_cast<std::int64_t>(v.y()) + kKeyHalf);
  const auto z = static_cast<std::uint64_t>(static_cast<std::int64_t>(v.z()) + kKeyHalf);
  *key = x | (y << 21) | (z << 42);
  return true;
}

// One point per voxel of the scan's finite points, in the sensor frame (the first that
// fell into it): the fit's source.
Cloud::Ptr Downsample(const Cloud& points_sensor, double voxel_m) {
  auto out = std::make_shared<Cloud>();
  std::unordered_set<std::uint64_t> seen;
  seen.reserve(points_sensor.size() / 4 + 16);
  for (const pcl::PointXYZ& p : points_sensor) {
    std::uint64_t key = 0;
    if (!VoxelKey(p.getVector3fMap().cast<double>(), voxel_m, &key)) continue;
    if (seen.insert(key).second) out->push_back(p);
  }
  out->width = static_cast<std::uint32_t>(out->size());
  out->height = 1;
  return out;
}

double RotationAngle(const Eigen::Matrix3d& R) {
  return Eigen::AngleAxisd(R).angle();
}

Eigen::Isometry3d Rigid(const Eigen::Matrix4f& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>().cast<double>();
  out.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  out.translation() = T.topRightCorner<3, 1>().cast<double>();
  return out;
}

pcl::PointCloud<pcl::PointNormal>::Ptr WithNormals(const Cloud::Ptr& cloud) {
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(cloud);
  ne.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
  ne.setKSearch(12);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  pcl::concatenateFields(*cloud, normals, *out);
  // Points whose neighbourhood gave no normal (NaN) would poison the fit.
  pcl::PointCloud<pcl::PointNormal>::Ptr kept = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  for (const auto& p : *out)
    if (std::isfinite(p.normal_x) && std::isfinite(p.normal_y) && std::isfinite(p.normal_z))
      kept->push_back(p);
  kept->width = static_cast<std::uint32_t>(kept->size());
  kept->height = 1;
  return kept;
}

// PCL's point-to-plane step, kept from leaving the fit with a non-finite transformation:
// on too few pairs, or pairs whose planes leave a direction unconstrained (a map of one
// wall), the linear system is singular. The step then moves nothing, the fit converges
// where it is, and the checks after it judge it.
class GuardedPointToPlane
    : public pcl::registration::TransformationEstimationPointToPlaneLLS<pcl::PointNormal,
                                                                         pcl::PointNormal> {
 public:
  using Base = pcl::registration::TransformationEstimationPointToPlaneLLS<pcl::PointNormal,
                                                                           pcl::PointNormal>;
  using Base::estimateRigidTransformation;
  void estimateRigidTransformation(const pcl::PointCloud<pcl::PointNormal>& source,
                                   const pcl::PointCloud<pcl::PointNormal>& target,
                                   const pcl::Correspondences& pairs,
                                   Matrix4& T) const override {
    T.setIdentity();
    if (pairs.size() < 6) return;
    Base::estimateRigidTransformation(source, target, pairs, T);
    if (!T.allFinite()) T.setIdentity();
  }
};

struct Fit {
  bool converged = false;
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();
};

}  // namespace

const char* ToString(RegisterOptions::Method m) {
  for (const auto& c : EnumChoices(m))
    if (c.value == m) return c.name;
  return "?";
}

const char* ToString(RegisterResult::Status s) {
  switch (s) {
    case RegisterResult::Status::kDisabled: return "disabled";
    case RegisterResult::Status::kFirstScan: return "first_scan";
    case RegisterResult::Status::kRegistered: return "registered";
    case RegisterResult::Status::kNotConverged: return "not_converged";
    case RegisterResult::Status::kLowOverlap: return "low_overlap";
    case RegisterResult::Status::kPoorFit: return "poor_fit";
    case RegisterResult::Status::kJump: return "jump";
    case RegisterResult::Status::kTooFewPoints: return "too_few_points";
  }
  return "?";
}

TrajectoryError ComputeTrajectoryError(const std::vector<Eigen::Isometry3d>& estimate,
                                       const std::vector<Eigen::Isometry3d>& reference) {
  TrajectoryError e;
  e.poses = static_cast<int>(std::min(estimate.size(), reference.size()));
  double t2 = 0.0, yaw2 = 0.0, rot2 = 0.0;
  for (int i = 0; i < e.poses; ++i) {
    const Eigen::Isometry3d& a = estimate[i];
    const Eigen::Isometry3d& b = reference[i];
    const double dt = (a.translation() - b.translation()).norm();
    const double dyaw =
        std::abs(std::remainder(RobotPoseOf(a).yaw_rad - RobotPoseOf(b).yaw_rad, 2.0 * kPi)) /
        kDegToRad;
    const double drot = RotationAngle(a.linear().transpose() * b.linear()) / kDegToRad;
    t2 += dt * dt;
    yaw2 += dyaw * dyaw;
    rot2 += drot * drot;
    e.max_m = std::max(e.max_m, dt);
    e.max_yaw_deg = std::max(e.max_yaw_deg, dyaw);
    e.max_rot_deg = std::max(e.max_rot_deg, drot);
  }
  if (e.poses > 0) {
    e.rmse_m = std::sqrt(t2 / e.poses);
    e.rmse_yaw_deg = std::sqrt(yaw2 / e.poses);
    e.rmse_rot_deg = std::sqrt(rot2 / e.poses);
  }
  return e;
}

void RegisterOptions::Validate() const {
  RequireOption(voxel_m >= 0.01 && voxel_m <= 2.0, "register.voxel_m", "must be in [0.01, 2] m");
  RequireOption(map_radius_m >= 1.0 && map_radius_m <= 1000.0, "register.map_radius_m",
                "must be in [1, 1000] m");
  RequireOption(map_max_points >= 1000 && map_max_points <= 20000000, "register.map_max_points",
                "must be in [1000, 2e7]");
  RequireOption(max_correspondence_m > 0.0 && max_correspondence_m <= 20.0,
                "register.max_correspondence_m", "must be in (0, 20] m");
  RequireOption(coarse_factor >= 1.0 && coarse_factor <= 20.0, "register.coarse_factor",
                "must be in [1, 20]");
  RequireOption(fine_correspondence_m > 0.0 && fine_correspondence_m <= max_correspondence_m,
                "register.fine_correspondence_m", "must be in (0, max_correspondence_m]");
  RequireOption(max_iterations >= 1 && max_iterations <= 1000, "register.max_iterations",
                "must be in [1, 1000]");
  RequireOption(ndt_resolution_m >= 0.1 && ndt_resolution_m <= 10.0, "register.ndt_resolution_m",
                "must be in [0.1, 10] m");
  RequireOption(inlier_m > 0.0 && inlier_m <= 5.0, "register.inlier_m", "must be in (0, 5] m");
  RequireOption(min_overlap >= 0.0 && min_overlap <= 1.0, "register.min_overlap",
                "must be in [0, 1]");
  RequireOption(max_rmse_m > 0.0 && max_rmse_m <= 5.0, "register.max_rmse_m", "must be in (0, 5] m");
  RequireOption(near_overlap_slack >= 0.0 && near_overlap_slack <= 1.0,
                "register.near_overlap_slack", "must be in [0, 1]");
  RequireOption(max_jump_m >= 0.0 && max_jump_m <= 100.0, "register.max_jump_m",
                "must be in [0, 100] m");
  RequireOption(max_jump_per_m >= 0.0 && max_jump_per_m <= 10.0, "register.max_jump_per_m",
                "must be in [0, 10]");
  RequireOption(max_jump_rad >= 0.0 && max_jump_rad <= kPi, "register.max_jump_rad",
                "must be in [0, pi] rad");
  RequireOption(max_jump_rad_per_m >= 0.0 && max_jump_rad_per_m <= kPi,
                "register.max_jump_rad_per_m", "must be in [0, pi] rad per m");
  RequireOption(max_jump_rad_per_rad >= 0.0 && max_jump_rad_per_rad <= 1.0,
                "register.max_jump_rad_per_rad", "must be in [0, 1] rad per rad turned");
  RequireOption(yaw_seeds >= 1 && yaw_seeds <= 72, "register.yaw_seeds", "must be in [1, 72]");
}

// The scans registered so far, one point per voxel in the world frame, bounded by
// map_max_points (the voxels farthest from the latest scan are dropped first). Each keeps
// its surface normal, turned towards the sensor that saw it: the side of the surface it
// lies on. A map of points cannot otherwise tell the two faces of a wall apart, and a scan
// from the next room, which sees the other face 0.12 m away, is pulled onto the first.
struct Registration::LocalMap {
  struct Entry {
    pcl::PointXYZ point;
    Eigen::Vector3f normal;  // unit, on the side the surface was seen from
  };
  std::unordered_map<std::uint64_t, Entry> voxels;

  // `points_sensor` (one scan, thinned) placed by T_world_sensor.
  void Add(const Cloud::Ptr& points_sensor, const Eigen::Isometry3d& T_world_sensor,
           double voxel_m) {
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    ne.setInputCloud(points_sensor);
    ne.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
    ne.setKSearch(12);
    ne.setViewPoint(0.0f, 0.0f, 0.0f);  // the sensor: normals are turned towards it
    pcl::PointCloud<pcl::Normal> normals;
    ne.compute(normals);
    const Eigen::Isometry3f T = T_world_sensor.cast<float>();
    for (std::size_t k = 0; k < points_sensor->size() && k < normals.size(); ++k) {
      const Eigen::Vector3f n = normals[k].getNormalVector3fMap();
      if (!n.allFinite()) continue;  // too few neighbours for a normal
      pcl::PointXYZ p;
      p.getVector3fMap() = T * (*points_sensor)[k].getVector3fMap();
      std::uint64_t key = 0;
      if (!VoxelKey(p.getVector3fMap().cast<double>(), voxel_m, &key)) continue;
      voxels.emplace(key, Entry{p, T.linear() * n});
    }
  }
  void Prune(const Eigen::Vector3d& center, std::size_t max_points) {
    if (voxels.size() <= max_points) return;
    // Keep the nearest 90% of the limit, so that pruning is not needed on every scan.
    std::vector<std::pair<float, std::uint64_t>> by_distance;
    by_distance.reserve(voxels.size());
    const Eigen::Vector3f c = center.cast<float>();
    for (const auto& [key, e] : voxels)
      by_distance.emplace_back((e.point.getVector3fMap() - c).squaredNorm(), key);
    const std::size_t keep = max_points * 9 / 10;
    std::nth_element(by_distance.begin(), by_distance.begin() + static_cast<long>(keep),
                     by_distance.end());
    for (std::size_t i = keep; i < by_distance.size(); ++i) voxels.erase(by_distance[i].second);
  }
  // The points within radius_m of `center` on surfaces that face it (it lies on the side
  // they were seen from), with their normals.
  pcl::PointCloud<pcl::PointNormal>::Ptr Near(const Eigen::Vector3d& center,
                                              double radius_m) const {
    auto out = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
    const float r2 = static_cast<float>(radius_m * radius_m);
    const Eigen::Vector3f c = center.cast<float>();
    for (const auto& [key, e] : voxels) {
      const Eigen::Vector3f d = c - e.point.getVector3fMap();
      if (d.squaredNorm() > r2 || d.dot(e.normal) <= 0.0f) continue;
      pcl::PointNormal p;
      p.getVector3fMap() = e.point.getVector3fMap();
      p.getNormalVector3fMap() = e.normal;
      out->push_back(p);
    }
    out->width = static_cast<std::uint32_t>(out->size());
    out->height = 1;
    return out;
  }
};

Registration::Registration(const RegisterOptions& options)
    : options_(options), map_(std::make_unique<LocalMap>()) {
  options_.Validate();
}
Registration::~Registration() = default;
Registration::Registration(Registration&&) noexcept = default;
Registration& Registration::operator=(Registration&&) noexcept = default;

int Registration::map_points() const { return static_cast<int>(map_->voxels.size()); }

std::size_t Registration::MemoryBytes() const {
  // An unordered_map node holds the key, the point and a next pointer; plus a bucket.
  return map_->voxels.size() * (sizeof(std::uint64_t) + sizeof(LocalMap::Entry) + 2 * sizeof(void*)) +
         map_->voxels.bucket_count() * sizeof(void*);
}

namespace {

// One scan against one local map, fitted from as many starts and with as many pair
// distances as asked: the method's object is built once, so that what it derives from the
// clouds (GICP's covariances, NDT's cells, the normals, the k-d trees) is derived once.
class Aligner {
 public:
  // `target_normals_world`: the target with the local map's normals (point-to-plane
  // fits against them; the other methods take `target_world`, the same points).
  Aligner(const RegisterOptions& o, const Cloud::Ptr& source_sensor, const Cloud::Ptr& target_world,
          const pcl::PointCloud<pcl::PointNormal>::Ptr& target_normals_world)
      : method_(o.method) {
    switch (method_) {
      case RegisterOptions::Method::kGicp:
        gicp_.setInputSource(source_sensor);
        gicp_.setInputTarget(target_world);
        gicp_.setTransformationEpsilon(1e-6);
        break;
      case RegisterOptions::Method::kNdt:
        ndt_.setResolution(static_cast<float>(o.ndt_resolution_m));
        ndt_.setStepSize(0.1);
        ndt_.setTransformationEpsilon(1e-4);
        ndt_.setInputSource(source_sensor);
        ndt_.setInputTarget(target_world);
        break;
      case RegisterOptions::Method::kPointToPlane: {
        const auto source = WithNormals(source_sensor);
        usable_ = source->size() >= 10 && target_normals_world->size() >= 10;
        icp_.setTransformationEstimation(std::make_shared<GuardedPointToPlane>());
        icp_.setInputSource(source);
        icp_.setInputTarget(target_normals_world);
        icp_.setTransformationEpsilon(1e-6);
        break;
      }
    }
  }

  Fit Run(const Eigen::Isometry3d& T_start, double max_correspondence_m, int iterations) {
    Fit fit;
    if (!usable_) return fit;
    const Eigen::Matrix4f guess = T_start.matrix().cast<float>();
    Eigen::Matrix4f result = guess;
    switch (method_) {
      case RegisterOptions::Method::kGicp: {
        gicp_.setMaxCorrespondenceDistance(max_correspondence_m);
        gicp_.setMaximumIterations(iterations);
        Cloud aligned;
        gicp_.align(aligned, guess);
        fit.converged = gicp_.hasConverged();
        result = gicp_.getFinalTransformation();
        break;
      }
      case RegisterOptions::Method::kNdt: {
        ndt_.setMaximumIterations(iterations);
        Cloud aligned;
        ndt_.align(aligned, guess);
        fit.converged = ndt_.hasConverged();
        result = ndt_.getFinalTransformation();
        break;
      }
      case RegisterOptions::Method::kPointToPlane: {
        icp_.setMaxCorrespondenceDistance(max_correspondence_m);
        icp_.setMaximumIterations(iterations);
        pcl::PointCloud<pcl::PointNormal> aligned;
        icp_.align(aligned, guess);
        fit.converged = icp_.hasConverged();
        result = icp_.getFinalTransformation();
        break;
      }
    }
    fit.converged = fit.converged && result.allFinite();
    if (fit.converged) fit.T_world_sensor = Rigid(result);
    return fit;
  }

 private:
  RegisterOptions::Method method_;
  bool usable_ = true;
  pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp_;
  pcl::NormalDistributionsTransform<pcl::PointXYZ, pcl::PointXYZ> ndt_;
  pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal> icp_;
};

// How `source` placed by T lies on the target: the share of its points within inlier_m
// of a target point, their RMS distance, and the median distance of all of them.
struct Score {
  double overlap = 0.0, rmse_m = 0.0, median_m = 0.0;
};
Score ScoreFit(const pcl::KdTreeFLANN<pcl::PointXYZ>& tree, const Cloud& source_sensor,
               const Eigen::Isometry3d& T, double inlier_m) {
  Score score;
  const Eigen::Isometry3f Tf = T.cast<float>();
  std::vector<int> index(1);
  std::vector<float> d2(1);
  std::vector<float> all2;
  all2.reserve(source_sensor.size());
  const float limit2 = static_cast<float>(inlier_m * inlier_m);
  int inliers = 0;
  double sum2 = 0.0;
  for (const pcl::PointXYZ& p : source_sensor) {
    pcl::PointXYZ q;
    q.getVector3fMap() = Tf * p.getVector3fMap();
    if (tree.nearestKSearch(q, 1, index, d2) != 1) continue;
    all2.push_back(d2[0]);
    if (d2[0] <= limit2) {
      ++inliers;
      sum2 += d2[0];
    }
  }
  score.overlap = source_sensor.empty() ? 0.0 : static_cast<double>(inliers) / source_sensor.size();
  score.rmse_m = inliers > 0 ? std::sqrt(sum2 / inliers) : 0.0;
  if (!all2.empty()) {
    std::nth_element(all2.begin(), all2.begin() + static_cast<long>(all2.size() / 2), all2.end());
    score.median_m = std::sqrt(all2[all2.size() / 2]);
  }
  return score;
}

}  // namespace

RegisterResult Registration::Run(const Scan& scan) {
  RegisterResult r;
  const Eigen::Isometry3d& T_reported = scan.T_world_sensor;
  r.T_world_sensor = T_reported;
  r.T_world_seed = T_reported;
  if (!options_.enabled) return r;

  // A scan without points keeps its seed (the reported pose with the last correction,
  // not the bare odometry) and its leg counts towards the jump bound, as one with too
  // few points to fit.
  const Cloud::Ptr source =
      scan.points_sensor ? Downsample(*scan.points_sensor, options_.voxel_m) : Cloud::Ptr(new Cloud);
  // The seed: the reported pose with the last correction, or (no odometry) the last pose.
  const Eigen::Isometry3d T_seed =
      !have_last_ ? T_reported : options_.odometry ? T_correction_ * T_reported : T_last_used_;
  r.T_world_seed = T_seed;
  r.T_world_sensor = T_seed;
  // The motion since the last scan whose pose the map fixed, step by step: refused fits
  // in between leave the seed with the odometry's error over all of it.
  // The step is what the odometry integrated where the scan says (its path, not only the
  // displacement between the two poses), else the displacement.
  const Eigen::Isometry3d T_moved = T_last_reported_.inverse() * T_reported;
  auto at_least = [](double from_poses, double integrated) {
    return std::isfinite(integrated) ? std::max(from_poses, integrated) : from_poses;
  };
  const double step_m = have_last_ ? at_least(T_moved.translation().norm(), scan.odometry_driven_m) : 0.0;
  const double step_rad =
      have_last_ ? at_least(RotationAngle(T_moved.linear()), scan.odometry_turned_rad) : 0.0;
  const double driven_m = driven_since_fix_m_ + step_m;
  const double turned_rad = turned_since_fix_rad_ + step_rad;

  auto finish = [&](const Eigen::Isometry3d& T_used) {
    const Eigen::Isometry3d delta = T_seed.inverse() * T_used;
    r.correction_m = delta.translation().norm();
    r.correction_rad = RotationAngle(delta.linear());
    r.T_world_sensor = T_used;
    // Only a scan whose pose is known joins the map: one that kept an uncertain seed would
    // hold the next scans to its error.
    if (r.status == RegisterResult::Status::kRegistered ||
        r.status == RegisterResult::Status::kFirstScan || map_->voxels.empty()) {
      map_->Add(source, T_used, options_.voxel_m);
      map_->Prune(T_used.translation(), static_cast<std::size_t>(options_.map_max_points));
    }
    const bool fixed = r.status == RegisterResult::Status::kRegistered ||
                       r.status == RegisterResult::Status::kFirstScan;
    driven_since_fix_m_ = fixed ? 0.0 : driven_m;
    turned_since_fix_rad_ = fixed ? 0.0 : turned_rad;
    have_last_ = true;
    T_last_reported_ = T_reported;
    T_last_used_ = T_used;
    return r;
  };

  if (map_->voxels.empty()) {
    r.status = RegisterResult::Status::kFirstScan;
    return finish(T_seed);
  }
  const auto target_normals = map_->Near(T_seed.translation(), options_.map_radius_m);
  const auto target = std::make_shared<Cloud>();
  pcl::copyPointCloud(*target_normals, *target);
  r.map_points = static_cast<int>(target->size());
  if (source->size() < 50 || target->size() < 50) {
    r.status = RegisterResult::Status::kTooFewPoints;
    r.note = "the scan (" + std::to_string(source->size()) + " voxels) or the local map (" +
             std::to_string(target->size()) + ") is too small to fit";
    return finish(T_seed);
  }
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(target);
  r.median_distance_seed_m = ScoreFit(tree, *source, T_seed, options_.inlier_m).median_m;
  r.median_distance_m = r.median_distance_seed_m;

  // Without odometry, the heading is unknown: a coarse fit from each of yaw_seeds headings
  // about the sensor's vertical axis, and the one that overlaps most is refined.
  Eigen::Isometry3d T_start = T_seed;
  if (!options_.odometry && options_.yaw_seeds > 1) {
    // On the scan thinned to three voxels: a heading is told apart by the walls alone.
    const Cloud::Ptr coarse_source = Downsample(*source, 3.0 * options_.voxel_m);
    Aligner coarse_aligner(options_, coarse_source, target, target_normals);
    double best_overlap = -1.0;
    for (int k = 0; k < options_.yaw_seeds; ++k) {
      Eigen::Isometry3d T_k = T_seed;
      T_k.linear() = T_seed.linear() *
                     Eigen::AngleAxisd(2.0 * kPi * k / options_.yaw_seeds, Eigen::Vector3d::UnitZ())
                         .toRotationMatrix();
      const Fit coarse = coarse_aligner.Run(T_k, 4.0 * options_.max_correspondence_m,
                                            std::max(5, options_.max_iterations / 2));
      if (!coarse.converged) continue;
      const double overlap =
          ScoreFit(tree, *coarse_source, coarse.T_world_sensor, 2.0 * options_.inlier_m).overlap;
      if (overlap > best_overlap) {
        best_overlap = overlap;
        T_start = coarse.T_world_sensor;
      }
    }
  }

  // Coarse to fine: pairs up to coarse_factor x max_correspondence_m pull a seed that is
  // far off in, pairs up to max_correspondence_m align it, and pairs within
  // fine_correspondence_m settle it, so that the part of the scan new to the map, which
  // has no partner there, does not drag it. (Tried and measured worse on the office with
  // drift: a near-to-fine schedule competing with this one and with the seed, by the
  // share of points within fine_correspondence_m of the map. It now runs only when this
  // one's fit fails the checks: near_retry.)
  const bool ndt = options_.method == RegisterOptions::Method::kNdt;
  const double fine_m = options_.fine_correspondence_m;
  Aligner aligner(options_, source, target, target_normals);
  auto run_schedule = [&](const std::vector<double>& schedule_m) {
    Fit fit;
    fit.T_world_sensor = T_start;
    fit.converged = true;
    for (double correspondence_m : schedule_m) {
      const Fit step = aligner.Run(fit.T_world_sensor, correspondence_m, options_.max_iterations);
      if (!step.converged) return step;
      fit = step;
    }
    return fit;
  };
  // A fit is checked: enough of the scan near the map, a small residual there, and (with
  // odometry) a correction the odometry's error can explain; `why` says what failed.
  const double allowed_m = options_.max_jump_m + options_.max_jump_per_m * driven_m;
  const double allowed_rad = options_.max_jump_rad + options_.max_jump_rad_per_m * driven_m +
                             options_.max_jump_rad_per_rad * turned_rad;
  struct Checked {
    RegisterResult::Status status = RegisterResult::Status::kNotConverged;
    Score score;
    std::string why = "the fit did not converge";
  };
  auto check = [&](const Fit& fit) {
    Checked c;
    if (!fit.converged) return c;
    c.score = ScoreFit(tree, *source, fit.T_world_sensor, options_.inlier_m);
    const Eigen::Isometry3d delta = T_seed.inverse() * fit.T_world_sensor;
    const double jump_m = delta.translation().norm();
    const double jump_rad = RotationAngle(delta.linear());
    char buf[200];
    buf[0] = '\0';
    if (c.score.overlap < options_.min_overlap) {
      c.status = RegisterResult::Status::kLowOverlap;
      std::snprintf(buf, sizeof(buf), "%.0f%% of the scan overlaps the map, less than %.0f%%",
                    100.0 * c.score.overlap, 100.0 * options_.min_overlap);
    } else if (c.score.rmse_m > options_.max_rmse_m) {
      c.status = RegisterResult::Status::kPoorFit;
      std::snprintf(buf, sizeof(buf), "RMS distance %.3f m after the fit, more than %.3f m",
                    c.score.rmse_m, options_.max_rmse_m);
    } else if (options_.odometry && (jump_m > allowed_m || jump_rad > allowed_rad)) {
      c.status = RegisterResult::Status::kJump;
      std::snprintf(buf, sizeof(buf),
                    "the fit moves the pose %.2f m and %.1f deg from the odometry's, more than "
                    "the %.2f m and %.1f deg %.1f m of driving and %.0f deg of turning can "
                    "explain",
                    jump_m, jump_rad / kDegToRad, allowed_m, allowed_rad / kDegToRad, driven_m,
                    turned_rad / kDegToRad);
    } else {
      c.status = RegisterResult::Status::kRegistered;
    }
    c.why = buf;
    return c;
  };
  Fit fit = run_schedule(
      ndt ? std::vector<double>{options_.max_correspondence_m}
          : std::vector<double>{options_.coarse_factor * options_.max_correspondence_m,
                                options_.max_correspondence_m, fine_m});
  Checked checked = check(fit);
  // The coarse stage's wide pairs can pull a seed that was nearly right into a wrong
  // alignment (a wall matched to the next one); such a fit fails the checks. The seed
  // is then fitted again without it, from near to fine pairs, and that fit is used if it
  // passes. (Refused, it would leave the next scans' seeds to the odometry alone.)
  if (checked.status != RegisterResult::Status::kRegistered && options_.near_retry && !ndt &&
      options_.coarse_factor > 1.0) {
    const Fit near_fit = run_schedule({options_.max_correspondence_m, fine_m});
    Checked near_checked = check(near_fit);
    if (near_checked.status == RegisterResult::Status::kRegistered) {
      r.note = "registered without the coarse stage (" + checked.why + " with it)";
      fit = near_fit;
      checked = std::move(near_checked);
    }
  }
  // Two alignments may fit the map about as well, one of them far from the seed: a
  // corridor's walls hold the pose across it but hardly along it, and the coarse stage
  // may slide the scan along it. A fit that moves the seed farther than
  // max_jump_m is therefore set against one from the seed without the coarse stage;
  // where that one passes, nearer to the seed by more than inlier_m, with an overlap at
  // most near_overlap_slack below, the odometry decides for it.
  // (A fit that is the near one already, from the retry above, has nothing to compare.)
  if (checked.status == RegisterResult::Status::kRegistered && options_.prefer_near_fit && !ndt &&
      options_.coarse_factor > 1.0 && options_.odometry && r.note.empty()) {
    const double moved_m = (T_seed.inverse() * fit.T_world_sensor).translation().norm();
    if (moved_m > options_.max_jump_m) {
      const Fit near_fit = run_schedule({options_.max_correspondence_m, fine_m});
      Checked near_checked = check(near_fit);
      const double near_moved_m = (T_seed.inverse() * near_fit.T_world_sensor).translation().norm();
      if (near_checked.status == RegisterResult::Status::kRegistered &&
          near_moved_m < moved_m - options_.inlier_m &&
          near_checked.score.overlap >= checked.score.overlap - options_.near_overlap_slack) {
        char buf[160];
        std::snprintf(buf, sizeof(buf),
                      "registered without the coarse stage: it fits as well %.2f m nearer the seed",
                      moved_m - near_moved_m);
        r.note = buf;
        fit = near_fit;
        checked = std::move(near_checked);
      }
    }
  }
  r.status = checked.status;
  const Score& score = checked.score;
  r.overlap = score.overlap;
  r.rmse_m = score.rmse_m;
  if (r.status == RegisterResult::Status::kRegistered) {
    r.median_distance_m = score.median_m;
    if (options_.odometry) T_correction_ = fit.T_world_sensor * T_reported.inverse();
    return finish(fit.T_world_sensor);
  }
  r.note = checked.why;
  return finish(T_seed);
}

}  // namespace roomex

#include "sim/scanner.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace roomex::sim {
namespace {
constexpr double kDeg = kDegToRad;

std::vector<Eigen::Vector3f> RayDirections(const SensorOptions& s) {
  std::vector<Eigen::Vector3f> dirs;
  const std::vector<double> az = s.Azimuths();
  const std::vector<double> el = s.Elevations();
  dirs.reserve(az.size() * el.size());
  for (double e : el) {
    for (double a : az) {
      const double ca = std::cos(a * kDeg), sa = std::sin(a * kDeg);
      const double ce = std::cos(e * kDeg), se = std::sin(e * kDeg);
      if (s.model == SensorOptions::Model::kSpinning) {
        dirs.emplace_back(ce * ca, ce * sa, se);
      } else {
        // Pan-tilt: the scan plane (x-y) is pitched by the tilt angle about y, so
        // positive tilt looks up: R_y(-e) * (cos a, sin a, 0).
        dirs.emplace_back(ce * ca, sa, se * ca);
      }
    }
  }
  return dirs;
}
}  // namespace

struct Scanner::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

Scanner::Scanner(const TriangleMesh& mesh, const SensorOptions& sensor, unsigned seed)
    : impl_(std::make_unique<Impl>()), sensor_(sensor), rng_(seed) {
  sensor_.Validate();
  if (mesh.triangles.empty()) throw std::runtime_error("simulated scanner: the world has no triangles");
  impl_->device = rtcNewDevice("threads=1");
  if (!impl_->device) throw std::runtime_error("simulated scanner: cannot create an Embree device");
  impl_->scene = rtcNewScene(impl_->device);
  RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                        RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                        mesh.vertices.size()));
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    v[3 * i] = mesh.vertices[i].x();
    v[3 * i + 1] = mesh.vertices[i].y();
    v[3 * i + 2] = mesh.vertices[i].z();
  }
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0,
                                                             RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                             mesh.triangles.size()));
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int j = 0; j < 3; ++j) {
      if (mesh.triangles[i][j] >= mesh.vertices.size())
        throw std::runtime_error("simulated scanner: triangle " + std::to_string(i) +
                                 " indexes a missing vertex");
      idx[3 * i + j] = mesh.triangles[i][j];
    }
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl_->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl_->scene);
  directions_ = RayDirections(sensor_);
}

Scanner::~Scanner() = default;

double Scanner::CastM(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_m) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(o.x());
  rh.ray.org_y = static_cast<float>(o.y());
  rh.ray.org_z = static_cast<float>(o.z());
  rh.ray.dir_x = static_cast<float>(d.x());
  rh.ray.dir_y = static_cast<float>(d.y());
  rh.ray.dir_z = static_cast<float>(d.z());
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = static_cast<float>(max_m);
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0.0f;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::numeric_limits<double>::infinity();
  return rh.ray.tfar;
}

Scan Scanner::Take(const Eigen::Isometry3d& T_world_sensor, int id, double stamp_s) {
  Scan scan;
  scan.id = id;
  scan.stamp_s = stamp_s;
  scan.T_world_sensor = T_world_sensor;
  scan.points_sensor.reset(new Cloud);
  scan.points_sensor->reserve(directions_.size());
  const Eigen::Matrix3d R = T_world_sensor.rotation();
  const Eigen::Vector3d o = T_world_sensor.translation();
  std::normal_distribution<double> noise(0.0, sensor_.range_noise_sigma_m);
  for (const Eigen::Vector3f& d_s : directions_) {
    const Eigen::Vector3d d_w = R * d_s.cast<double>();
    const double r = CastM(o, d_w, sensor_.max_range_m);
    if (!std::isfinite(r)) continue;
    const double rn = sensor_.range_noise_sigma_m > 0 ? r + noise(rng_) : r;
    if (rn < sensor_.min_range_m || rn > sensor_.max_range_m) continue;
    const Eigen::Vector3f p = (rn * d_s.cast<double>()).cast<float>();
    scan.points_sensor->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  scan.points_sensor->width = static_cast<std::uint32_t>(scan.points_sensor->size());
  scan.points_sensor->height = 1;
  scan.points_sensor->is_dense = true;
  scan.points_sensor->sensor_origin_ = Eigen::Vector4f(o.x(), o.y(), o.z(), 0.0f);
  scan.points_sensor->sensor_orientation_ = Eigen::Quaternionf(R.cast<float>());
  return scan;
}

Eigen::Isometry3d SensorPoseAt(const Pose2& pose, const SensorOptions& sensor) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(Eigen::Vector3d(pose.x_m, pose.y_m, sensor.mount_height_m));
  T.rotate(Eigen::AngleAxisd(pose.yaw_rad, Eigen::Vector3d::UnitZ()));
  return T;
}

}  // namespace roomex::sim

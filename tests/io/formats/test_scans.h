// Synthetic scans for the message and journal tests: seeded, so the same id gives the
// same scan, with a general rigid pose and random points.
#pragma once

#include <gtest/gtest.h>

#include <random>

#include "stages/types.h"

namespace roomex::io {

inline Scan MakeTestScan(int id, int points) {
  std::mt19937 rng(static_cast<uint32_t>(id) * 31 + 1);
  std::uniform_real_distribution<float> u(-20.f, 20.f);
  Scan s;
  s.id = id;
  s.stamp_s = 1000.25 + 0.5 * id;
  s.T_world_sensor.setIdentity();
  s.T_world_sensor.rotate(Eigen::AngleAxisd(0.3 * id + 0.1, Eigen::Vector3d(1, 2, 3).normalized()));
  s.T_world_sensor.translation() = Eigen::Vector3d(1.5 * id, -2.0, 0.8);
  s.points_sensor.reset(new Cloud);
  for (int i = 0; i < points; ++i)
    s.points_sensor->push_back(pcl::PointXYZ(u(rng), u(rng), u(rng)));
  return s;
}

// Bit-identical: id, stamp, pose and every coordinate.
inline void ExpectSameScan(const Scan& a, const Scan& b) {
  ASSERT_EQ(a.id, b.id);
  EXPECT_EQ(a.stamp_s, b.stamp_s) << "scan " << a.id;
  EXPECT_EQ(a.T_world_sensor.matrix(), b.T_world_sensor.matrix()) << "scan " << a.id;
  ASSERT_EQ(a.points_sensor->size(), b.points_sensor->size()) << "scan " << a.id;
  for (std::size_t i = 0; i < a.points_sensor->size(); ++i) {
    const pcl::PointXYZ& p = (*a.points_sensor)[i];
    const pcl::PointXYZ& q = (*b.points_sensor)[i];
    ASSERT_TRUE(p.x == q.x && p.y == q.y && p.z == q.z) << "scan " << a.id << " point " << i;
  }
}

}  // namespace roomex::io

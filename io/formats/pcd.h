// PCD files as roomex scans: reading (ascii, binary, binary_compressed) into a Cloud with
// the VIEWPOINT as T_world_sensor, and writing. The header is validated against the file
// size before anything is allocated (io/pcd_header.h says why pcl::io::loadPCDFile is
// not used on files from elsewhere).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>

#include "io/formats/pcd_header.h"
#include "stages/types.h"

namespace roomex::io {

struct PcdScan {
  Cloud::Ptr points_sensor;            // finite points, unorganized (height 1), sensor frame
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();  // the VIEWPOINT
  bool has_viewpoint = false;          // false: the file had no VIEWPOINT (identity)
  PcdDataFormat format = PcdDataFormat::kBinary;
  std::uint64_t points_in_file = 0;    // WIDTH*HEIGHT, NaN points included
  std::uint64_t dropped_nonfinite = 0; // NaN or infinite points left out
};

// Reads and validates only the header. Throws FormatError naming the file and the field,
// std::runtime_error when the file cannot be read.
PcdHeader ReadPcdHeader(const std::string& path);
// Reads a whole PCD. NaN and infinite points are dropped and counted, not an error; zero
// points is a valid, empty cloud. Throws as ReadPcdHeader.
PcdScan ReadPcd(const std::string& path);
// The VIEWPOINT (tx ty tz qw qx qy qz) as T_world_sensor; the quaternion is normalized.
Eigen::Isometry3d ViewpointPose(const PcdHeader& header);

// Writes x y z (float) of every point, unorganized, with VIEWPOINT = T_world_sensor written
// to 17 digits. Through a temporary file and a rename. Throws std::runtime_error.
void WritePcd(const std::string& path, const Cloud& cloud, const Eigen::Isometry3d& T_world_sensor,
              PcdDataFormat format);

}  // namespace roomex::io

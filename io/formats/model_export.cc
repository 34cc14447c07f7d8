#include "io/formats/model_export.h"

#include <stdexcept>

#include "io/formats/octomap_export.h"
#include "io/formats/pcd.h"
#include "io/formats/ply.h"

namespace roomex::io {

void WriteCloudPly(const std::string& path, const Cloud& cloud) {
  WritePlyBinary(path, cloud);  // x y z only: PCL's writer adds a camera element
}

void WriteCloudPcd(const std::string& path, const Cloud& cloud) {
  if (cloud.empty()) throw std::runtime_error(path + ": the dense model is empty");
  WritePcd(path, cloud, Eigen::Isometry3d::Identity(), PcdDataFormat::kBinary);
}

BuildingModelInfo WriteBuildingOccupancy(const ScanStore& scans, const VoxelOptions& voxel,
                                         const Eigen::AlignedBox3d& bounds_world,
                                         const std::string& ot_path,
                                         const std::string& bt_path) {
  VoxelModel model(voxel, bounds_world, {}, /*clip=*/true);
  for (int i = 0; i < scans.size(); ++i) model.Integrate(scans.Get(i));
  BuildingModelInfo info;
  info.dims = model.dims();
  info.counts = model.CountInFootprint();
  info.bytes = model.MemoryBytes();
  WriteColorTree(ot_path, model);
  WriteBinaryTree(bt_path, model);
  return info;
}

}  // namespace roomex::io

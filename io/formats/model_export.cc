#include "io/model_export.h"

#include <pcl/io/pcd_io.h>

#include <stdexcept>

#include "io/ply.h"
#include "io/run_folder.h"

namespace roomex::io {

void WriteCloudPly(const std::string& path, const Cloud& cloud) {
  const std::string tmp = path + ".tmp";
  WritePlyBinary(tmp, cloud);  // x y z only: PCL's writer adds a camera element
  CommitFileAtomic(tmp, path);
}

void WriteCloudPcd(const std::string& path, const Cloud& cloud) {
  const std::string tmp = path + ".tmp";
  Cloud c = cloud;
  c.width = static_cast<std::uint32_t>(c.size());
  c.height = 1;
  if (c.empty()) throw std::runtime_error(path + ": the dense model is empty");
  if (pcl::io::savePCDFileBinary(tmp, c) != 0)
    throw std::runtime_error(path + ": cannot write the PCD file");
  CommitFileAtomic(tmp, path);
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
  model.WriteColorTree(ot_path);
  model.WriteBinaryTree(bt_path);
  return info;
}

}  // namespace roomex::io

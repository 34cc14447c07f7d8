#include "io/formats/model_export.h"

#include <algorithm>
#include <ostream>
#include <stdexcept>
#include <vector>

#include "io/formats/atomic_file.h"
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

void WriteDenseModel(const DenseModel& dense, const std::string& ply_path,
                     const std::string& pcd_path) {
  const std::size_t n = dense.CountPoints();  // exact: spilled tiles merged
  if (n == 0) throw std::runtime_error(pcd_path + ": the dense model is empty");
  // Both files in one pass over the tiles, so that each spilled tile is read and merged
  // once for the two (each commits only if both bodies were written in full).
  WriteFileAtomicStream(ply_path, [&](std::ostream& ply) {
    ply << "ply\nformat binary_little_endian 1.0\ncomment written by roomex\nelement vertex " << n
        << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    WriteFileAtomicStream(pcd_path, [&](std::ostream& pcd) {
      pcd << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\n"
             "TYPE F F F\nCOUNT 1 1 1\nWIDTH "
          << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n << "\nDATA binary\n";
      std::vector<float> xyz;
      dense.ForEachTile([&](const Cloud& tile) {
        xyz.clear();
        for (const pcl::PointXYZ& p : tile.points) xyz.insert(xyz.end(), {p.x, p.y, p.z});
        const auto bytes = static_cast<std::streamsize>(xyz.size() * sizeof(float));
        ply.write(reinterpret_cast<const char*>(xyz.data()), bytes);
        pcd.write(reinterpret_cast<const char*>(xyz.data()), bytes);
      });
      // The PLY's body must be written in full before the PCD commits.
      if (!ply.flush()) throw std::runtime_error(ply_path + ": write failed");
    });
  });
}

BuildingModelInfo WriteBuildingOccupancy(const ScanStore& scans, const VoxelOptions& voxel,
                                         const Eigen::AlignedBox3d& bounds_world,
                                         const std::string& ot_path,
                                         const std::string& bt_path) {
  VoxelModel model(voxel, bounds_world, {}, /*clip=*/true);
  // Collapsed whenever the tree has doubled since the last prune: the free air and the
  // surfaces of the rooms done settle at OctoMap's clamping bounds, and the tree then
  // holds about what the last scans left unsettled, not a node per voxel of the building.
  std::size_t pruned_nodes = 0;
  for (int i = 0; i < scans.size(); ++i) {
    model.Integrate(scans.Get(i));
    if (model.octree_nodes() > std::max<std::size_t>(2 * pruned_nodes, 1 << 20)) {
      model.PruneOctree();
      pruned_nodes = model.octree_nodes();
    }
  }
  BuildingModelInfo info;
  info.dims = model.dims();
  info.counts = model.CountInFootprint();
  info.bytes = model.MemoryBytes();
  // The .bt first: it turns the octree to maximum likelihood and prunes it in place, so
  // that the colour tree of the .ot (built from the dense snapshot, which stays as it
  // was) is not held beside the full log-odds tree of the building.
  WriteBinaryTreeInPlace(bt_path, &model);
  WriteColorTree(ot_path, model);
  return info;
}

}  // namespace roomex::io

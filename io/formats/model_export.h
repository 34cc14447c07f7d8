// Exports of the dense model: the accumulated cloud as binary PLY and binary PCD, and
// the whole building's occupancy as OctoMap trees (colour by state .ot, plain .bt).
// Every file is written to a temporary name, synced and renamed into place.
#pragma once

#include <string>

#include "pipeline/scan_store.h"
#include "stages/dense.h"
#include "stages/types.h"
#include "stages/voxel.h"

namespace roomex::io {

void WriteCloudPly(const std::string& path, const Cloud& cloud);  // binary little-endian
void WriteCloudPcd(const std::string& path, const Cloud& cloud);  // binary
// The same two files from the dense model, streamed tile by tile (its spilled tiles are
// read back one at a time): the whole cloud is never in memory. The points are those
// of DenseModel::ToCloud, in the same order.
void WriteDenseModel(const DenseModel& dense, const std::string& ply_path,
                     const std::string& pcd_path);

struct BuildingModelInfo {
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();
  VoxelModel::Counts counts;
  std::size_t bytes = 0;  // the model's memory while it was built
};
// Traces every stored scan into one voxel model over `bounds_world` and writes it as
// `ot_path` (colour by state, unseen included) and `bt_path`. The model is built here,
// after the exploration, and released on return.
BuildingModelInfo WriteBuildingOccupancy(const ScanStore& scans, const VoxelOptions& voxel,
                                         const Eigen::AlignedBox3d& bounds_world,
                                         const std::string& ot_path,
                                         const std::string& bt_path);

}  // namespace roomex::io

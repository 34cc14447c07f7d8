// The dense model's tiles on disk while the robot is away from them (stages/dense.h):
// one file per tile, <dir>/tile_<x>_<y>.bin, written atomically. The format is this
// program's own scratch space (the exports are model/dense.ply and .pcd): "RXDT", a
// version, the voxel count, then the voxels as they are in memory.
#pragma once

#include <string>
#include <vector>

#include "stages/dense.h"

namespace roomex::io {

class DenseTileFiles : public DenseTileStore {
 public:
  // Empties (or creates) `dir`: tiles of an earlier session are not this one's.
  explicit DenseTileFiles(std::string dir);
  void Write(const DenseTileKey& tile, const std::vector<DenseVoxel>& voxels) override;
  std::vector<DenseVoxel> Read(const DenseTileKey& tile) const override;
  void Remove(const DenseTileKey& tile) override;
  const std::string& dir() const { return dir_; }

 private:
  std::string PathOf(const DenseTileKey& tile) const;
  std::string dir_;
};

}  // namespace roomex::io

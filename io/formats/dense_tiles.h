// The dense model's tiles on disk while the robot is away from them (stages/dense.h):
// one file per tile, <dir>/tile_<x>_<y>.bin. The format is this program's own scratch
// space (the exports are model/dense.ply and .pcd): a sequence of chunks, one per
// Append, each "RXDT", a version, the voxel count, then the voxels as they are in
// memory. A voxel may appear in several chunks; the reader (DenseModel) sums them.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "stages/dense.h"

namespace roomex::io {

class DenseTileFiles : public DenseTileStore {
 public:
  // Empties (or creates) `dir`: tiles of an earlier session are not this one's.
  explicit DenseTileFiles(std::string dir);
  // Appends one chunk, without reading the file. A failed write (a full disk) cuts the
  // file back to what it held and throws naming it: no chunk is ever half there. If even
  // the cut fails, the tile is marked torn: every later Append and Read of it throws.
  void Append(const DenseTileKey& tile, const std::vector<DenseVoxel>& voxels) override;
  // Rewrites the tile as one chunk, through an atomic commit (the old file stays whole
  // if it fails).
  void Replace(const DenseTileKey& tile, const std::vector<DenseVoxel>& voxels) override;
  // Every chunk's voxels in order; throws naming the file if it is missing, damaged or
  // declares more voxels than a tile can hold.
  std::vector<DenseVoxel> Read(const DenseTileKey& tile) const override;
  void Remove(const DenseTileKey& tile) override;
  const std::string& dir() const { return dir_; }

 private:
  std::string PathOf(const DenseTileKey& tile) const;
  std::string dir_;
  std::set<DenseTileKey> torn_;  // a failed append that could not be cut back
};

}  // namespace roomex::io

// A picture of a voxel model like the paper's Fig. 5: an isometric view of the voxels
// below a cut height, occupied red, unseen green, the 3D candidates (PP) blue and the
// unseen voxels the chosen view will see white.
#pragma once

#include <string>

#include "stages/nbv3d.h"
#include "stages/voxel.h"

namespace roomex::io {

struct VoxelFigureOptions {
  double cut_height_m = 1.3;   // voxels above this are left out (to see inside)
  double voxel_px = 12.0;      // screen size of one voxel edge
  std::string title;
};

// `last` may be null (then only occupied and unseen voxels are drawn).
void WriteVoxelFigureSvg(const std::string& path, const VoxelModel& model,
                         const Nbv3dResult* last, const VoxelFigureOptions& options);

}  // namespace roomex::io

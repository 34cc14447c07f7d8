// OctoMap exports of a voxel model: the colour tree (.ot), every voxel of the model's
// footprint colour-coded by state (occupied red, empty white, candidate blue, unseen
// green, unseen stored with occupancy probability exactly 0.5), and the binary tree
// (.bt), OctoMap's maximum-likelihood occupancy. Both go through an atomic commit
// (io/formats/atomic_file.h) and write nothing to the console.
#pragma once

#include <string>
#include <vector>

#include "stages/voxel.h"

namespace roomex::io {

void WriteColorTree(const std::string& path, const VoxelModel& model,
                    const std::vector<VoxelIndex>& candidates = {});
void WriteBinaryTree(const std::string& path, const VoxelModel& model);
// The same from the model's own octree, made maximum likelihood and pruned in place
// (VoxelModel::OctreeToMaxLikelihoodPruned) instead of in a copy: for the building's
// model, whose tree is the export's largest allocation.
void WriteBinaryTreeInPlace(const std::string& path, VoxelModel* model);

}  // namespace roomex::io

#include "io/formats/octomap_export.h"

#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <ostream>
#include <stdexcept>

#include "io/formats/atomic_file.h"

namespace roomex::io {

namespace {
// ColorOcTree's own pruning compares occupancy only and gives the merged node its
// children's average colour, which would blend a candidate into the free air around it.
// This one collapses eight children only when both value and colour agree, so that every
// voxel reads back as it was written. The file is an ordinary ColorOcTree's.
class ColorKeepingTree : public octomap::ColorOcTree {
 public:
  using octomap::ColorOcTree::ColorOcTree;
  bool isNodeCollapsible(const octomap::ColorOcTreeNode* node) const override {
    if (!nodeChildExists(node, 0)) return false;
    const octomap::ColorOcTreeNode* first = getNodeChild(node, 0);
    if (nodeHasChildren(first)) return false;
    for (unsigned int i = 1; i < 8; ++i) {
      if (!nodeChildExists(node, i)) return false;
      const octomap::ColorOcTreeNode* c = getNodeChild(node, i);
      if (nodeHasChildren(c) || !(*c == *first)) return false;
    }
    return true;
  }
};
}  // namespace

void WriteColorTree(const std::string& path, const VoxelModel& model,
                    const std::vector<VoxelIndex>& candidates) {
  const Eigen::Vector3i& dims = model.dims();
  ColorKeepingTree out(model.voxel_size_m());
  const float occupied = out.getClampingThresMaxLog();
  const float empty = out.getClampingThresMinLog();
  std::vector<std::uint8_t> is_candidate(
      static_cast<std::size_t>(dims.x()) * dims.y() * dims.z(), 0);
  for (const VoxelIndex& v : candidates)
    if (model.Inside(v)) is_candidate[model.Linear(v)] = 1;
  for (int z = 0; z < dims.z(); ++z) {
    for (int y = 0; y < dims.y(); ++y)
      for (int x = 0; x < dims.x(); ++x) {
        if (!model.InFootprint(x, y)) continue;
        const VoxelIndex v(x, y, z);
        const Eigen::Vector3d c = model.Center(v);
        octomap::OcTreeKey k;
        if (!out.coordToKeyChecked(c.x(), c.y(), c.z(), k)) continue;
        switch (model.State(v)) {
          case VoxelState::kOccupied:
            out.updateNode(k, occupied, true);
            out.setNodeColor(k, 220, 30, 30);
            break;
          case VoxelState::kEmpty:
            out.updateNode(k, empty, true);
            if (is_candidate[model.Linear(v)]) out.setNodeColor(k, 40, 80, 230);
            else out.setNodeColor(k, 255, 255, 255);
            break;
          case VoxelState::kUnseen:
            out.setNodeValue(k, 0.0f, true);
            out.setNodeColor(k, 40, 200, 60);
            break;
        }
      }
    // Every pair of layers completes the finest blocks of 2 x 2 x 2 voxels: those alike
    // (free air, unseen space, in one colour) collapse now, so that the tree never holds
    // every voxel of a building's footprint at once, only the layers not yet pruned.
    if (z % 2 == 1) out.prune();
  }
  out.prune();
  WriteFileAtomicStream(path, [&out, &path](std::ostream& s) {
    if (!out.write(s)) throw std::runtime_error(path + ": cannot write the colour octree");
  });
}

namespace {
// The .bt header as OcTree::writeBinaryConst writes it, then the data: the library's
// writeBinaryConst also prints " done." on stderr (Debian builds it with debug output),
// which would land between a command's progress lines. `tree` must be at maximum
// likelihood and pruned, as OcTree::writeBinary makes it.
void WriteMaxLikelihoodTree(const std::string& path, const octomap::OcTree& tree) {
  WriteFileAtomicStream(path, [&tree, &path](std::ostream& s) {
    s << "# Octomap OcTree binary file\n# (feel free to add / change comments, but leave the "
         "first line as it is!)\n#\n"
      << "id " << tree.getTreeType() << "\n"
      << "size " << tree.size() << "\n"
      << "res " << tree.getResolution() << "\n"
      << "data\n";
    tree.writeBinaryData(s);
    if (!s.good()) throw std::runtime_error(path + ": cannot write the octree");
  });
}
}  // namespace

void WriteBinaryTree(const std::string& path, const VoxelModel& model) {
  // A copy (OcTree::writeBinary would change the model's own tree).
  octomap::OcTree tree(model.octree());
  tree.toMaxLikelihood();
  tree.prune();
  WriteMaxLikelihoodTree(path, tree);
}

void WriteBinaryTreeInPlace(const std::string& path, VoxelModel* model) {
  model->OctreeToMaxLikelihoodPruned();
  WriteMaxLikelihoodTree(path, model->octree());
}

}  // namespace roomex::io

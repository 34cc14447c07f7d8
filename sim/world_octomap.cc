// LoadOctoMapWorld: an OctoMap OcTree of a real building as a simulated world.
// Binary (.bt, "# Octomap OcTree binary file") and full (.ot, "# Octomap OcTree file")
// files are told apart by their first line, not their extension. The node data is
// walked before OctoMap reads it: OctoMap's readers recurse without a depth limit and
// read on past the end of a truncated file, into uninitialised bytes.
//
// What becomes of the map (voxel layer k spans [k, k + 1) * resolution in the file's z):
// - Occupied leaves (pruned ones are larger than the resolution) become boxes; runs of
//   equal leaves along x or y (whichever gives fewer boxes) are merged into one box.
// - The floor is the bottom of the lowest layer holding at least half as much free
//   volume as the freest layer (free space ends at the floor); the world is shifted so
//   that it lies at z = 0 and leaves wholly below the floor's top layer are dropped
//   (nothing can see them). The walls are as high as a high percentile of the occupied
//   volume above the floor; there need be no ceiling.
// - A map column is drivable when its body band holds no occupied voxel and enough known
//   free ones; everything else is the world's keep-out area (unknown space is not
//   drivable). The start is the drivable column with the largest clearance in the
//   largest region the robot's centre can roam, among columns known free at scanner
//   height.
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/world.h"

namespace roomex::sim {

void OctoMapWorldOptions::Validate() const {
  auto req = [](bool ok, const char* field, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("octomap world.") + field + ": " + what);
  };
  req(robot_radius_m > 0.0 && robot_radius_m < 5.0, "robot_radius_m", "must be in (0, 5)");
  req(body_min_m >= 0.0, "body_min_m", "must be >= 0");
  req(body_max_m > body_min_m && body_max_m <= 10.0, "body_max_m", "must be in (body_min_m, 10]");
  req(min_known_free_fraction > 0.0 && min_known_free_fraction <= 1.0, "min_known_free_fraction",
      "must be in (0, 1]");
  req(scanner_min_m >= 0.0, "scanner_min_m", "must be >= 0");
  req(scanner_max_m >= scanner_min_m && scanner_max_m <= 10.0, "scanner_max_m",
      "must be in [scanner_min_m, 10]");
  req(wall_height_percentile > 0.0 && wall_height_percentile <= 1.0, "wall_height_percentile",
      "must be in (0, 1]");
}

namespace {

constexpr int kTreeDepth = 16;                 // OctoMap's depth: leaves there have the resolution
constexpr double kMinResolutionM = 0.001;      // finer than this is not a building map
constexpr double kMaxResolutionM = 10.0;
constexpr std::size_t kMaxHeaderBytes = 65536;  // the text header ends long before this
const char kBinaryMagic[] = "# Octomap OcTree binary file";
const char kFullMagic[] = "# Octomap OcTree file";

std::string ReadFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(path + ": cannot open the OctoMap file (missing or not a file)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the OctoMap file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw std::runtime_error(path + ": error reading the OctoMap file");
  return ss.str();
}

// A header line, shortened and with control bytes replaced, for an error message.
std::string Printable(const std::string& line) {
  std::string out;
  for (char ch : line.substr(0, 60)) out += (ch >= 32 && ch < 127) ? ch : '?';
  return line.size() > 60 ? out + "..." : out;
}

struct Header {
  bool binary = true;  // .bt node data (2 bytes a node) or .ot (value and child mask)
  std::string id;      // the tree type, "OcTree" for the trees read here
  std::uint64_t size = 0;  // nodes, the root included
  double resolution_m = 0.0;
  std::size_t data_offset = 0;  // first byte of the node data
};

// The text header, as OctoMap writes it: the magic line, then "id", "size", "res" lines
// (and '#' comments) up to a line "data".
Header ParseHeader(const std::string& path, const std::string& data) {
  if (data.empty()) throw std::runtime_error(path + ": empty file (not an OctoMap)");
  std::size_t pos = data.find('\n');
  std::string first = data.substr(0, std::min(pos, kMaxHeaderBytes));
  if (!first.empty() && first.back() == '\r') first.pop_back();
  Header h;
  if (first.compare(0, sizeof(kBinaryMagic) - 1, kBinaryMagic) == 0) {
    h.binary = true;
  } else if (first.compare(0, sizeof(kFullMagic) - 1, kFullMagic) == 0) {
    h.binary = false;
  } else {
    throw std::runtime_error(path + ": not an OctoMap file: the first line is '" +
                             Printable(first) + "', expected '" + kBinaryMagic + "' or '" +
                             kFullMagic + "'");
  }
  bool have_id = false, have_size = false, have_res = false;
  while (pos != std::string::npos) {
    const std::size_t begin = pos + 1;
    if (begin > kMaxHeaderBytes)
      throw std::runtime_error(path + ": the OctoMap header has no 'data' line in its first " +
                               std::to_string(kMaxHeaderBytes) + " bytes");
    pos = data.find('\n', begin);
    std::string line = data.substr(begin, pos == std::string::npos ? std::string::npos : pos - begin);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string key;
    if (!(ls >> key) || key[0] == '#') continue;
    if (key == "data") {
      if (pos == std::string::npos) break;  // the file ends before its data
      h.data_offset = pos + 1;
      if (!have_id || !have_size || !have_res)
        throw std::runtime_error(path + ": the OctoMap header lacks its " +
                                 std::string(!have_id ? "'id'" : !have_size ? "'size'" : "'res'") +
                                 " line");
      return h;
    }
    std::string value, extra;
    if (!(ls >> value) || (ls >> extra))
      throw std::runtime_error(path + ": bad OctoMap header line '" + Printable(line) + "'");
    char* end = nullptr;
    if (key == "id") {
      h.id = value;
      have_id = true;
    } else if (key == "size") {
      const unsigned long long n = std::strtoull(value.c_str(), &end, 10);
      if (value[0] == '-' || end != value.c_str() + value.size() || n > 0xFFFFFFFFull)
        throw std::runtime_error(path + ": bad node count in the OctoMap header: '" +
                                 Printable(value) + "'");
      h.size = n;
      have_size = true;
    } else if (key == "res") {
      h.resolution_m = std::strtod(value.c_str(), &end);
      if (end != value.c_str() + value.size())
        throw std::runtime_error(path + ": bad resolution in the OctoMap header: '" +
                                 Printable(value) + "'");
      have_res = true;
    }
    // Other keys: OctoMap skips them with a warning, and so do we (silently).
  }
  throw std::runtime_error(path + ": the OctoMap file ends inside its header (truncated?)");
}

void CheckHeader(const std::string& path, const Header& h) {
  if (h.id != "OcTree")
    throw std::runtime_error(path + ": the OctoMap holds a '" + Printable(h.id) +
                             "', not an OcTree (only occupancy OcTrees are read)");
  if (!std::isfinite(h.resolution_m) || !(h.resolution_m > 0.0)) {
    std::ostringstream os;
    os << path << ": the OctoMap resolution " << h.resolution_m << " is not a positive number";
    throw std::runtime_error(os.str());
  }
  if (h.resolution_m < kMinResolutionM || h.resolution_m > kMaxResolutionM) {
    std::ostringstream os;
    os << path << ": the OctoMap resolution " << h.resolution_m << " m is outside ["
       << kMinResolutionM << ", " << kMaxResolutionM << "] m";
    throw std::runtime_error(os.str());
  }
  if (h.size == 0) throw std::runtime_error(path + ": the OctoMap is empty (0 nodes)");
}

// Walks the node data as OctoMap's reader will (depth first, children in order) without
// building anything, and fails on what would make OctoMap read past the end, recurse
// deeper than the tree's depth or disagree with the header's node count.
void CheckNodeData(const std::string& path, const std::string& data, const Header& h) {
  const std::size_t record = h.binary ? 2 : 5;  // .ot: a float log-odds and a child mask
  std::size_t at = h.data_offset;
  std::uint64_t nodes = 0;
  struct Frame {
    int depth;
    int pending;  // children still to read
  };
  std::vector<Frame> stack;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(path + ": malformed OctoMap data at node " + std::to_string(nodes) +
                             " (byte " + std::to_string(at) + "): " + what);
  };
  // Reads the node at `depth`; returns the children that follow it in the stream.
  auto read_node = [&](int depth) {
    if (data.size() - at < record)
      fail("the file ends there (truncated: " + std::to_string(data.size()) + " bytes, header says " +
           std::to_string(h.size) + " nodes)");
    ++nodes;
    if (nodes > h.size) fail("more nodes than the header's " + std::to_string(h.size));
    int pending = 0;
    if (h.binary) {
      // Two bits a child: 01 free leaf, 10 occupied leaf, 11 inner node (its own record
      // follows), 00 none. Leaves have no record of their own.
      const auto bits = static_cast<unsigned>(static_cast<unsigned char>(data[at])) |
                        static_cast<unsigned>(static_cast<unsigned char>(data[at + 1])) << 8;
      int children = 0;
      for (int i = 0; i < 8; ++i) {
        const unsigned code = (bits >> (2 * i)) & 3u;
        if (code == 0) continue;
        ++children;
        if (code == 3) {
          if (depth + 1 >= kTreeDepth) fail("an inner node below the tree's depth of 16");
          ++pending;
        } else {
          ++nodes;  // a leaf child
          if (nodes > h.size) fail("more nodes than the header's " + std::to_string(h.size));
        }
      }
      if (children == 0) fail("an inner node without children");
    } else {
      float log_odds = 0.0f;
      std::memcpy(&log_odds, data.data() + at, sizeof(log_odds));
      if (!std::isfinite(log_odds)) fail("a non-finite occupancy value");
      const auto mask = static_cast<unsigned char>(data[at + 4]);
      for (int i = 0; i < 8; ++i) pending += (mask >> i) & 1;
      if (pending > 0 && depth >= kTreeDepth) fail("children below the tree's depth of 16");
    }
    at += record;
    return pending;
  };
  stack.push_back({0, read_node(0)});
  while (!stack.empty()) {
    if (stack.back().pending == 0) {
      stack.pop_back();
      continue;
    }
    --stack.back().pending;
    const int depth = stack.back().depth + 1;
    stack.push_back({depth, read_node(depth)});
  }
  if (nodes != h.size)
    fail("the data holds " + std::to_string(nodes) + " nodes, the header says " +
         std::to_string(h.size));
}

std::unique_ptr<octomap::OcTree> ReadTree(const std::string& path, const std::string& data,
                                          const Header& h) {
  std::istringstream in(data);
  std::unique_ptr<octomap::OcTree> tree;
  if (h.binary) {
    tree = std::make_unique<octomap::OcTree>(h.resolution_m);
    if (!tree->readBinary(in)) throw std::runtime_error(path + ": OctoMap could not read the binary tree");
  } else {
    std::unique_ptr<octomap::AbstractOcTree> any(octomap::AbstractOcTree::read(in));
    if (!any) throw std::runtime_error(path + ": OctoMap could not read the tree");
    auto* as_octree = dynamic_cast<octomap::OcTree*>(any.get());
    if (!as_octree)
      throw std::runtime_error(path + ": the OctoMap holds a '" + any->getTreeType() +
                               "', not an OcTree");
    any.release();
    tree.reset(as_octree);
  }
  if (tree->size() != h.size)
    throw std::runtime_error(path + ": OctoMap read " + std::to_string(tree->size()) +
                             " nodes, the header says " + std::to_string(h.size));
  return tree;
}

// A leaf, or a box of merged leaves, in voxels: [i0, i0 + n) along each axis.
struct VoxelBox {
  std::int64_t i0[3];
  std::int64_t n[3];
};

// Merges runs of equal cubes that touch along `axis` into one box each.
std::vector<VoxelBox> MergeRuns(std::vector<VoxelBox> cubes, int axis) {
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  std::sort(cubes.begin(), cubes.end(), [&](const VoxelBox& p, const VoxelBox& q) {
    if (p.n[0] != q.n[0]) return p.n[0] < q.n[0];
    if (p.i0[a] != q.i0[a]) return p.i0[a] < q.i0[a];
    if (p.i0[b] != q.i0[b]) return p.i0[b] < q.i0[b];
    return p.i0[axis] < q.i0[axis];
  });
  std::vector<VoxelBox> boxes;
  for (const VoxelBox& c : cubes) {
    if (!boxes.empty()) {
      VoxelBox& last = boxes.back();
      if (last.n[a] == c.n[a] && last.n[b] == c.n[b] && last.i0[a] == c.i0[a] &&
          last.i0[b] == c.i0[b] && last.i0[axis] + last.n[axis] == c.i0[axis]) {
        last.n[axis] += c.n[axis];
        continue;
      }
    }
    boxes.push_back(c);
  }
  return boxes;
}

// Layers [lo, hi] (relative to the floor layer) that intersect the height range
// (z0_m, z1_m) above the floor, for voxels of `res_m`.
void LayerRange(double z0_m, double z1_m, double res_m, std::int64_t* lo, std::int64_t* hi) {
  *lo = static_cast<std::int64_t>(std::floor(z0_m / res_m + 1e-9));
  *hi = static_cast<std::int64_t>(std::ceil(z1_m / res_m - 1e-9)) - 1;
  *hi = std::max(*hi, *lo);
}

}  // namespace

World LoadOctoMapWorld(const std::string& path, const OctoMapWorldOptions& options) {
  options.Validate();
  const std::string data = ReadFile(path);
  const Header header = ParseHeader(path, data);
  CheckHeader(path, header);
  CheckNodeData(path, data, header);
  const std::unique_ptr<octomap::OcTree> tree = ReadTree(path, data, header);
  const double res = tree->getResolution();

  // The leaves in voxels, and the free and occupied volume of every z layer.
  std::vector<VoxelBox> occupied, free_leaves;
  std::map<std::int64_t, std::pair<double, double>> layer_volume;  // layer -> (free, occupied)
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it) {
    const double size_m = it.getSize();
    const auto n = static_cast<std::int64_t>(std::llround(size_m / res));
    const octomap::point3d c = it.getCoordinate();
    VoxelBox leaf;
    for (int k = 0; k < 3; ++k) {
      const double lo_m = c(k) - 0.5 * size_m;
      if (!(std::abs(lo_m) <= kMaxWorldExtentM && std::abs(lo_m + size_m) <= kMaxWorldExtentM)) {
        std::ostringstream os;
        os << path << ": a leaf at (" << c.x() << ", " << c.y() << ", " << c.z()
           << ") m lies beyond the world extent of +-" << kMaxWorldExtentM << " m";
        throw std::runtime_error(os.str());
      }
      leaf.i0[k] = static_cast<std::int64_t>(std::llround(lo_m / res));
      leaf.n[k] = n;
    }
    const bool is_occupied = tree->isNodeOccupied(*it);
    (is_occupied ? occupied : free_leaves).push_back(leaf);
    for (std::int64_t z = leaf.i0[2]; z < leaf.i0[2] + n; ++z) {
      auto& v = layer_volume[z];
      (is_occupied ? v.second : v.first) += static_cast<double>(n * n);
    }
  }
  const std::size_t leaves_occupied = occupied.size();
  if (occupied.empty())
    throw std::runtime_error(path + ": the OctoMap has no occupied leaf (nothing to scan)");
  if (free_leaves.empty())
    throw std::runtime_error(path + ": the OctoMap has no free leaf: nowhere is known to be free "
                             "for the robot (was it built without ray casting?)");

  // The floor: where free space ends going down.
  double max_free = 0.0;
  for (const auto& [z, v] : layer_volume) max_free = std::max(max_free, v.first);
  std::int64_t floor_layer = 0;
  for (const auto& [z, v] : layer_volume) {
    if (v.first >= 0.5 * max_free) {
      floor_layer = z;
      break;
    }
  }
  const double floor_z_m = static_cast<double>(floor_layer) * res;
  double above_floor = 0.0;
  for (const auto& [z, v] : layer_volume)
    if (z >= floor_layer) above_floor += v.second;
  if (!(above_floor > 0.0)) {
    std::ostringstream os;
    os << path << ": nothing in the OctoMap is occupied above its floor (found at z = "
       << floor_z_m << " m)";
    throw std::runtime_error(os.str());
  }
  std::int64_t wall_top_layer = floor_layer;
  double cumulative = 0.0;
  for (const auto& [z, v] : layer_volume) {
    if (z < floor_layer) continue;
    cumulative += v.second;
    wall_top_layer = z;
    if (cumulative >= options.wall_height_percentile * above_floor) break;
  }
  const double wall_height_m = static_cast<double>(wall_top_layer + 1 - floor_layer) * res;

  // Leaves wholly below the floor's top layer are hidden from every ray from above.
  const std::size_t before_drop = occupied.size();
  occupied.erase(std::remove_if(occupied.begin(), occupied.end(),
                                [&](const VoxelBox& v) { return v.i0[2] + v.n[2] < floor_layer; }),
                 occupied.end());
  const std::size_t dropped = before_drop - occupied.size();

  // Columns of the map: how much of the body band and of the scanner's range is known
  // free, whether anything occupied is in the band or above it.
  std::int64_t x0 = occupied[0].i0[0], y0 = occupied[0].i0[1], x1 = x0, y1 = y0;
  for (const auto* set : {&occupied, &free_leaves})
    for (const VoxelBox& v : *set) {
      x0 = std::min(x0, v.i0[0]);
      y0 = std::min(y0, v.i0[1]);
      x1 = std::max(x1, v.i0[0] + v.n[0]);
      y1 = std::max(y1, v.i0[1] + v.n[1]);
    }
  const double columns = static_cast<double>(x1 - x0) * static_cast<double>(y1 - y0);
  if (columns > kMaxFloorPlanPixels) {
    std::ostringstream os;
    os << path << ": the OctoMap spans " << (x1 - x0) << " x " << (y1 - y0) << " columns of "
       << res << " m, more than the " << kMaxFloorPlanPixels << " a world's floor may have";
    throw std::runtime_error(os.str());
  }
  const int w = static_cast<int>(x1 - x0), h = static_cast<int>(y1 - y0);
  std::int64_t band_lo, band_hi, scan_lo, scan_hi;
  LayerRange(options.body_min_m, options.body_max_m, res, &band_lo, &band_hi);
  LayerRange(options.scanner_min_m, options.scanner_max_m, res, &scan_lo, &scan_hi);
  band_lo += floor_layer, band_hi += floor_layer, scan_lo += floor_layer, scan_hi += floor_layer;
  const std::size_t cells = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  std::vector<std::int32_t> free_band(cells, 0), free_scan(cells, 0);
  std::vector<std::uint8_t> occupied_band(cells, 0), occupied_above(cells, 0);
  auto overlap = [](const VoxelBox& v, std::int64_t lo, std::int64_t hi) {
    return std::max<std::int64_t>(0, std::min(hi + 1, v.i0[2] + v.n[2]) - std::max(lo, v.i0[2]));
  };
  auto for_columns = [&](const VoxelBox& v, auto&& f) {
    for (std::int64_t y = v.i0[1]; y < v.i0[1] + v.n[1]; ++y)
      for (std::int64_t x = v.i0[0]; x < v.i0[0] + v.n[0]; ++x)
        f(static_cast<std::size_t>(y - y0) * static_cast<std::size_t>(w) +
          static_cast<std::size_t>(x - x0));
  };
  for (const VoxelBox& v : free_leaves) {
    const auto in_band = static_cast<std::int32_t>(overlap(v, band_lo, band_hi));
    const auto in_scan = static_cast<std::int32_t>(overlap(v, scan_lo, scan_hi));
    if (in_band == 0 && in_scan == 0) continue;
    for_columns(v, [&](std::size_t i) {
      free_band[i] += in_band;
      free_scan[i] += in_scan;
    });
  }
  for (const VoxelBox& v : occupied) {
    const bool in_band = overlap(v, band_lo, band_hi) > 0;
    const bool above = v.i0[2] + v.n[2] > band_hi + 1;
    if (!in_band && !above) continue;
    for_columns(v, [&](std::size_t i) {
      occupied_band[i] |= in_band;
      occupied_above[i] |= above;
    });
  }
  const double band_layers = static_cast<double>(band_hi - band_lo + 1);
  const std::int32_t scan_layers = static_cast<std::int32_t>(scan_hi - scan_lo + 1);

  World world;
  world.name = std::filesystem::path(path).stem().string();
  world.wall_height_m = wall_height_m;
  KeepOutMap& keep_out = world.keep_out;
  keep_out.origin_world = Vec2(static_cast<double>(x0) * res, static_cast<double>(y0) * res);
  keep_out.resolution_m = res;
  keep_out.width = w;
  keep_out.height = h;
  keep_out.blocked.assign(cells, 1);
  // Drivable columns, with a border of non-drivable ones for the distance transform.
  cv::Mat1b drivable(h + 2, w + 2, static_cast<unsigned char>(0));
  std::size_t known_free_columns = 0, drivable_columns = 0, covered_columns = 0;
  for (int iy = 0; iy < h; ++iy)
    for (int ix = 0; ix < w; ++ix) {
      const std::size_t i = static_cast<std::size_t>(iy) * w + ix;
      const bool known_free =
          free_band[i] > 0 && free_band[i] >= options.min_known_free_fraction * band_layers - 1e-9;
      if (!known_free) continue;
      keep_out.blocked[i] = 0;  // the mesh blocks what is occupied in it
      ++known_free_columns;
      if (occupied_band[i]) continue;
      drivable(iy + 1, ix + 1) = 255;
      ++drivable_columns;
      covered_columns += occupied_above[i];
    }

  // The start: the most open spot, known free at scanner height, of the largest region
  // the robot's centre can roam.
  cv::Mat1f distance_px;
  cv::distanceTransform(drivable, distance_px, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  // A column's centre is half a column from the edge of the nearest blocked one.
  auto clearance_m = [&](int ix, int iy) { return (distance_px(iy + 1, ix + 1) - 0.5) * res; };
  cv::Mat1b roam(h, w, static_cast<unsigned char>(0));
  for (int iy = 0; iy < h; ++iy)
    for (int ix = 0; ix < w; ++ix)
      if (drivable(iy + 1, ix + 1) && clearance_m(ix, iy) > options.robot_radius_m) roam(iy, ix) = 255;
  cv::Mat labels, stats, centroids;
  const int regions = cv::connectedComponentsWithStats(roam, labels, stats, centroids, 4, CV_32S);
  std::vector<int> by_area;
  for (int r = 1; r < regions; ++r) by_area.push_back(r);
  std::sort(by_area.begin(), by_area.end(), [&](int a, int b) {
    return stats.at<int>(a, cv::CC_STAT_AREA) > stats.at<int>(b, cv::CC_STAT_AREA);
  });
  int start_region = -1, start_ix = -1, start_iy = -1;
  double start_clearance_m = 0.0;
  for (int r : by_area) {
    for (int iy = 0; iy < h; ++iy)
      for (int ix = 0; ix < w; ++ix) {
        if (labels.at<int>(iy, ix) != r) continue;
        if (free_scan[static_cast<std::size_t>(iy) * w + ix] < scan_layers) continue;
        if (clearance_m(ix, iy) > start_clearance_m) {
          start_clearance_m = clearance_m(ix, iy);
          start_ix = ix;
          start_iy = iy;
        }
      }
    if (start_ix >= 0) {
      start_region = r;
      break;
    }
  }
  if (start_region < 0) {
    std::ostringstream os;
    os << path << ": no start: no spot of the OctoMap is known free over the robot's body ("
       << options.body_min_m << " to " << options.body_max_m << " m above the floor at z = "
       << floor_z_m << " m) with " << options.robot_radius_m
       << " m of clearance and known free at scanner height (" << options.scanner_min_m << " to "
       << options.scanner_max_m << " m)";
    throw std::runtime_error(os.str());
  }
  world.start.x_m = keep_out.origin_world.x() + (start_ix + 0.5) * res;
  world.start.y_m = keep_out.origin_world.y() + (start_iy + 0.5) * res;
  world.start.yaw_rad = 0.0;

  // The boxes, shifted down by the floor height.
  std::vector<VoxelBox> boxes = occupied;
  if (options.merge_runs) {
    std::vector<VoxelBox> along_x = MergeRuns(occupied, 0);
    std::vector<VoxelBox> along_y = MergeRuns(occupied, 1);
    boxes = along_x.size() <= along_y.size() ? std::move(along_x) : std::move(along_y);
  }
  const std::size_t max_boxes = kMaxWorldTriangles / 12;
  if (boxes.size() > max_boxes)
    throw std::runtime_error(path + ": " + std::to_string(boxes.size()) + " boxes (from " +
                             std::to_string(leaves_occupied) +
                             " occupied leaves) are more than the " + std::to_string(max_boxes) +
                             " the world's triangle budget allows");
  world.mesh.vertices.reserve(8 * boxes.size());
  world.mesh.triangles.reserve(12 * boxes.size());
  for (const VoxelBox& b : boxes) {
    Eigen::Vector3d center, size;
    for (int k = 0; k < 3; ++k) {
      size[k] = static_cast<double>(b.n[k]) * res;
      center[k] = (static_cast<double>(b.i0[k]) + 0.5 * static_cast<double>(b.n[k])) * res;
    }
    center.z() -= floor_z_m;
    world.mesh.AddBox(center, size, 0.0);
  }

  const double column_m2 = res * res;
  const double roam_m2 = stats.at<int>(start_region, cv::CC_STAT_AREA) * column_m2;
  std::ostringstream note;
  note.setf(std::ios::fixed);
  note.precision(2);
  note << world.name << ": OcTree at " << res << " m, " << leaves_occupied << " occupied and "
       << free_leaves.size() << " free leaves; " << dropped << " occupied leaves under the floor dropped, "
       << occupied.size() << " merged into " << boxes.size() << " boxes (" << world.mesh.triangles.size()
       << " triangles). Floor at z = " << floor_z_m << " m in the file (moved to 0), walls "
       << wall_height_m << " m high; " << (drivable_columns ? 100.0 * covered_columns / drivable_columns : 0.0)
       << "% of the drivable floor has something occupied above the robot (a ceiling). ";
  note.precision(1);
  note << "Known free over the body band: " << known_free_columns * column_m2 << " m^2, drivable "
       << drivable_columns * column_m2 << " m^2; the rest is kept out. Start (" << world.start.x_m
       << ", " << world.start.y_m << ") with " << start_clearance_m << " m clearance, in a region of "
       << roam_m2 << " m^2 for the robot's centre (" << by_area.size() << " regions).";
  world.note = note.str();
  return world;
}

}  // namespace roomex::sim

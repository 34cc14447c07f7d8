#include "sim/ground_truth.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <deque>

#include "stages/plan.h"

namespace roomex::sim {
namespace {
using P3 = Eigen::Vector3d;

// Clips a polygon against z >= lo (sign = +1) or z <= hi (sign = -1).
std::vector<P3> ClipZ(const std::vector<P3>& poly, double z, int sign) {
  std::vector<P3> out;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const P3& a = poly[i];
    const P3& b = poly[(i + 1) % poly.size()];
    const bool ina = sign * (a.z() - z) >= 0, inb = sign * (b.z() - z) >= 0;
    if (ina) out.push_back(a);
    if (ina != inb) out.push_back(a + (b - a) * ((z - a.z()) / (b.z() - a.z())));
  }
  return out;
}

void MarkSegment(OccupancyGrid* g, const Vec2& a, const Vec2& b) {
  const int steps = static_cast<int>(std::ceil((b - a).norm() / (0.5 * g->resolution_m()))) + 1;
  for (int i = 0; i <= steps; ++i)
    g->SetFlag(g->ToCell(a + (b - a) * (static_cast<double>(i) / steps)), OccupancyGrid::kOccupied);
}

void FillConvex(OccupancyGrid* g, const std::vector<Vec2>& poly) {
  Eigen::AlignedBox2d box;
  for (const Vec2& p : poly) box.extend(p);
  const CellIndex lo = g->ToCell(box.min()), hi = g->ToCell(box.max());
  for (int iy = lo.iy; iy <= hi.iy; ++iy)
    for (int ix = lo.ix; ix <= hi.ix; ++ix) {
      const Vec2 c = g->ToWorld({ix, iy});
      bool pos = false, neg = false;
      for (std::size_t i = 0; i < poly.size(); ++i) {
        const Vec2 e = poly[(i + 1) % poly.size()] - poly[i];
        const Vec2 q = c - poly[i];
        const double cr = e.x() * q.y() - e.y() * q.x();
        pos |= cr > 0;
        neg |= cr < 0;
      }
      if (!(pos && neg)) g->SetFlag({ix, iy}, OccupancyGrid::kOccupied);
    }
}
}  // namespace

OccupancyGrid RasterizeBand(const TriangleMesh& mesh, double z_min, double z_max,
                            const GridOptions& options) {
  OccupancyGrid g(options);
  const Eigen::AlignedBox3d b = mesh.Bounds();
  if (b.isEmpty()) return g;
  g.Resize(b.min().head<2>(), b.max().head<2>());
  for (const auto& t : mesh.triangles) {
    std::vector<P3> poly = {mesh.vertices[t[0]].cast<double>(), mesh.vertices[t[1]].cast<double>(),
                            mesh.vertices[t[2]].cast<double>()};
    poly = ClipZ(poly, z_min, +1);
    if (poly.empty()) continue;
    poly = ClipZ(poly, z_max, -1);
    if (poly.empty()) continue;
    std::vector<Vec2> xy;
    for (const P3& p : poly) xy.push_back(p.head<2>());
    for (std::size_t i = 0; i < xy.size(); ++i) MarkSegment(&g, xy[i], xy[(i + 1) % xy.size()]);
    if (xy.size() >= 3) FillConvex(&g, xy);
  }
  return g;
}

namespace {
// The cells of `collision` the robot's body can cover: within its radius of a
// traversable cell connected to `start` (4-connected flood over the traversable mask).
std::vector<std::uint8_t> SweptCells(const OccupancyGrid& collision, const Vec2& start) {
  const int w = collision.width(), h = collision.height();
  std::vector<std::uint8_t> swept(static_cast<std::size_t>(w) * h, 0);
  // The robot's own planner starts where it does (a start among furniture snaps to the
  // nearest spot where the body fits).
  CellIndex s;
  double len_m = 0.0;
  if (!StartCell(collision, start, PlanOptions{}, &s, &len_m)) return swept;
  cv::Mat1b not_reached(h, w, static_cast<unsigned char>(255));
  std::deque<CellIndex> queue{s};
  not_reached(s.iy, s.ix) = 0;
  while (!queue.empty()) {
    const CellIndex c = queue.front();
    queue.pop_front();
    const CellIndex nbrs[4] = {{c.ix + 1, c.iy}, {c.ix - 1, c.iy}, {c.ix, c.iy + 1}, {c.ix, c.iy - 1}};
    for (const CellIndex& n : nbrs) {
      if (!collision.Traversable(n) || not_reached(n.iy, n.ix) == 0) continue;
      not_reached(n.iy, n.ix) = 0;
      queue.push_back(n);
    }
  }
  cv::Mat1f dist;
  cv::distanceTransform(not_reached, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  // The body reaches its radius around each centre cell, and half a cell more (cells
  // are judged by their centres).
  const float r_cells = static_cast<float>(collision.options().robot_radius_m /
                                           collision.resolution_m() + 0.5);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) swept[static_cast<std::size_t>(y) * w + x] = dist(y, x) <= r_cells;
  return swept;
}
}  // namespace

GroundTruth ComputeGroundTruth(const World& world, double scanner_height_m, double half_band_m,
                               double resolution_m, const OccupancyGrid* robot_collision) {
  GridOptions go;
  go.resolution_m = resolution_m;
  go.robot_radius_m = 0.0;
  go.max_cells = 2e8;  // a raster of the true world, bounded by the world's own budget
  go.margin_m = 0.5;
  OccupancyGrid g = RasterizeBand(world.mesh, scanner_height_m - half_band_m,
                                  scanner_height_m + half_band_m, go);
  GroundTruth gt;
  const CellIndex s = g.ToCell(world.start.xy());
  if (!g.Inside(s) || g.Occupied(s)) return gt;
  const std::vector<std::uint8_t> swept =
      robot_collision ? SweptCells(*robot_collision, world.start.xy()) : std::vector<std::uint8_t>{};
  auto in_swept = [&](const CellIndex& c) {
    const CellIndex r = robot_collision->ToCell(g.ToWorld(c));
    return robot_collision->Inside(r) && swept[robot_collision->Index(r)] != 0;
  };
  int connected_cells = 0;
  // Flood fill of free cells (4-connected) from the start; a fill that reaches the
  // grid's border has escaped the building and is cut there.
  std::vector<char> seen(static_cast<std::size_t>(g.width()) * g.height(), 0);
  std::deque<CellIndex> queue{s};
  seen[g.Index(s)] = 1;
  while (!queue.empty()) {
    const CellIndex c = queue.front();
    queue.pop_front();
    ++connected_cells;
    if (!robot_collision || in_swept(c)) ++gt.reachable_free_cells;
    const CellIndex nbrs[4] = {{c.ix + 1, c.iy}, {c.ix - 1, c.iy}, {c.ix, c.iy + 1}, {c.ix, c.iy - 1}};
    for (const CellIndex& n : nbrs) {
      if (!g.Inside(n) || g.Occupied(n) || seen[g.Index(n)]) continue;
      seen[g.Index(n)] = 1;
      queue.push_back(n);
    }
  }
  gt.reachable_free_area_m2 = gt.reachable_free_cells * resolution_m * resolution_m;
  gt.connected_free_area_m2 = connected_cells * resolution_m * resolution_m;
  return gt;
}

}  // namespace roomex::sim

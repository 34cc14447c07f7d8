#include "stages/grid_rooms.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <map>
#include <tuple>

#include "stages/polygon.h"
#include "stages/ring.h"

namespace roomex {
namespace {

// Whether segments ab and cd cross (proper intersections and touching, for non-adjacent
// edges of one ring).
bool SegmentsTouch(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  auto orient = [](const Vec2& p, const Vec2& q, const Vec2& r) {
    const double v = (q.x() - p.x()) * (r.y() - p.y()) - (q.y() - p.y()) * (r.x() - p.x());
    return (v > 1e-12) - (v < -1e-12);
  };
  const int o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (o1 != o2 && o3 != o4) return true;
  auto on = [](const Vec2& p, const Vec2& q, const Vec2& r) {  // r on segment pq
    return std::min(p.x(), q.x()) - 1e-12 <= r.x() && r.x() <= std::max(p.x(), q.x()) + 1e-12 &&
           std::min(p.y(), q.y()) - 1e-12 <= r.y() && r.y() <= std::max(p.y(), q.y()) + 1e-12;
  };
  return (o1 == 0 && on(a, b, c)) || (o2 == 0 && on(a, b, d)) || (o3 == 0 && on(c, d, a)) ||
         (o4 == 0 && on(c, d, b));
}

// A simple ring: no two non-adjacent edges touch (rings here have tens of vertices).
bool IsSimple(const Ring2& r) {
  const std::size_t n = r.size();
  if (n < 3) return false;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      if (j == i + 1 || (i == 0 && j == n - 1)) continue;
      if (SegmentsTouch(r[i], r[(i + 1) % n], r[j], r[(j + 1) % n])) return false;
    }
  return true;
}

// A simple counter-clockwise ring around the largest blob of `region` (cells of edge
// `res`, cell (0, 0)'s corner at `corner`), or empty. One-cell spurs and necks (a strip
// of explored cells along a wall, two blobs touching at a corner) would make the outline
// touch itself: the region is opened first, and the simplification grows until the ring
// is simple.
Ring2 Outline(const cv::Mat1b& region, const Vec2& corner, double res, double simplify_cells) {
  cv::Mat1b opened;
  cv::morphologyEx(region, opened, cv::MORPH_OPEN,
                   cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(opened, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  if (contours.empty()) return {};
  const auto largest = std::max_element(
      contours.begin(), contours.end(),
      [](const auto& a, const auto& b) { return cv::contourArea(a) < cv::contourArea(b); });
  for (double eps = std::max(simplify_cells, 0.5); eps <= 8.0; eps *= 2.0) {
    std::vector<cv::Point> simple;
    cv::approxPolyDP(*largest, simple, eps, true);
    if (simple.size() < 3) return {};
    Ring2 ring;
    for (const cv::Point& p : simple) ring.push_back(corner + res * Vec2(p.x + 0.5, p.y + 0.5));
    if (SignedArea(ring) < 0) std::reverse(ring.begin(), ring.end());
    if (IsSimple(ring)) return ring;
  }
  return {};
}

// A ring's vertices as image points (cells of `res`, cell (0, 0)'s corner at `origin`).
std::vector<cv::Point> ToPixels(const Ring2& ring, const Vec2& origin, double res) {
  std::vector<cv::Point> pts;
  pts.reserve(ring.size());
  for (const Vec2& v : ring) {
    const Vec2 p = (v - origin) / res;
    pts.emplace_back(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
  }
  return pts;
}

// A w x h image of cells of `res` (cell (0, 0)'s corner at `origin`), 1 inside any of
// `rooms` (those reaching into it), 0 elsewhere.
cv::Mat1b RoomMask(const std::vector<Room>& rooms, const Vec2& origin, double res, int w, int h) {
  const Eigen::AlignedBox2d image_box(origin, origin + res * Vec2(w, h));
  cv::Mat1b mask(h, w, static_cast<unsigned char>(0));
  for (const Room& r : rooms) {
    if (!r.bbox.isEmpty() && !r.bbox.intersects(image_box)) continue;
    const std::vector<cv::Point> pts = ToPixels(r.polygon, origin, res);
    if (pts.size() >= 3) cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{pts}, 1);
  }
  return mask;
}

// Whether the outer outline of `mask` would enclose a patch of at least `min_cells` that
// is not in it (a corridor that runs around a block of rooms).
bool EnclosesRoomSized(const cv::Mat1b& mask, double min_cells) {
  cv::Mat1b filled = mask.clone();
  std::vector<std::vector<cv::Point>> outer;
  cv::findContours(mask.clone(), outer, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::drawContours(filled, outer, -1, 255, cv::FILLED);
  const cv::Mat1b holes = filled & (mask == 0);
  cv::Mat1i labels, stats;
  cv::Mat1d centroids;
  const int n = cv::connectedComponentsWithStats(holes, labels, stats, centroids, 4);
  for (int k = 1; k < n; ++k)
    if (stats(k, cv::CC_STAT_AREA) >= min_cells) return true;
  return false;
}

// Union-find over basins (one per clearance peak), with each set's highest clearance,
// size and seed: the peak cell it grew from. Kept per basin, not per cell, so that the
// watershed of a whole building's grid holds three numbers per cell, not six.
struct Basins {
  std::vector<int> parent, size, seed;
  std::vector<float> peak;
  int Add(int cell, float clearance) {
    parent.push_back(static_cast<int>(parent.size()));
    size.push_back(1);
    seed.push_back(cell);
    peak.push_back(clearance);
    return parent.back();
  }
  int Find(int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void Merge(int from, int into) {
    parent[from] = into;
    size[into] += size[from];
    peak[into] = std::max(peak[into], peak[from]);
  }
};

// 2-3. A watershed of the clearance: the free cells, from the highest clearance down,
// each join the basin of a neighbour already flooded. Where basins meet at a saddle s,
// they stay two rooms when the lower peak p is a room's: p above half a doorway and s
// below it (a door, or any passage narrower than one), or p at least min_prominence
// above s (two rooms joined by an opening wider than a door: a room's clearance peaks at
// its middle and falls towards the opening). Otherwise the lower basin joins the
// higher. Two basins that are both long and thin at the saddle (corridor_elongation)
// join too, unless the saddle is a door: stretches of one corridor whose width changes.
// Basins smaller than min_cells then join the neighbour they share the longest border
// with. Labels: 1..n-1, 0 outside the free cells; returns n.
int Watershed(const cv::Mat1f& dist, const cv::Mat1b& free_mask, float door_half_cells,
              float prominence_cells, double corridor_elongation, int min_cells,
              cv::Mat1i* labels) {
  const int w = dist.cols, h = dist.rows, n = w * h;
  CV_Assert(dist.isContinuous() && free_mask.isContinuous() && free_mask.size() == dist.size());
  const float* clearance = dist.ptr<float>(0);  // by cell index y * w + x
  const unsigned char* is_free = free_mask.ptr<unsigned char>(0);
  // Cells by clearance, highest first (a counting sort on quarter cells).
  float max_d = 0.0f;
  for (int i = 0; i < n; ++i) max_d = std::max(max_d, clearance[i]);
  const int buckets = static_cast<int>(max_d * 4.0f) + 1;
  auto key = [&](int i) { return buckets - 1 - static_cast<int>(clearance[i] * 4.0f); };
  std::vector<int> start(buckets + 1, 0);
  for (int i = 0; i < n; ++i)
    if (is_free[i]) ++start[key(i) + 1];
  for (int k = 0; k < buckets; ++k) start[k + 1] += start[k];
  std::vector<int> order(start[buckets]);
  for (int i = 0; i < n; ++i)
    if (is_free[i]) order[start[key(i)]++] = i;

  // During the flood, labels holds each flooded cell's basin (-1 before); at the end,
  // its region's label.
  labels->create(h, w);
  labels->setTo(-1);
  int* basin = labels->ptr<int>(0);
  Basins b;
  auto is_room = [&](float peak, float saddle) {
    return peak > door_half_cells &&
           (saddle <= door_half_cells || (prominence_cells > 0 && peak - saddle >= prominence_cells));
  };
  // A basin's length over its width at flood level s: its cells above s cover about
  // length x 2 (peak - s). Two stretches of one corridor are both long and thin there.
  auto corridor_like = [&](int r, float s) {
    const double width = 2.0 * std::max(1.0f, b.peak[r] - s);
    return corridor_elongation > 0 && b.size[r] >= corridor_elongation * width * width;
  };
  // The 4-neighbours of cell i = y * w + x inside the image, in the order +x, -x, +y, -y.
  auto neighbours = [w, h](int i, int out[4]) {
    const int x = i % w, y = i / w;
    int k = 0;
    if (x + 1 < w) out[k++] = i + 1;
    if (x > 0) out[k++] = i - 1;
    if (y + 1 < h) out[k++] = i + w;
    if (y > 0) out[k++] = i - w;
    return k;
  };
  for (int i : order) {
    const float d = clearance[i];
    int roots[4], k_roots = 0;
    int main = -1;  // the basin of the highest flooded neighbour: the cell's own
    float main_d = -1.0f;
    int nb[4];
    const int n_nb = neighbours(i, nb);
    for (int k = 0; k < n_nb; ++k) {
      const int j = nb[k];
      if (basin[j] < 0) continue;
      const int r = b.Find(basin[j]);
      if (std::find(roots, roots + k_roots, r) == roots + k_roots) roots[k_roots++] = r;
      if (clearance[j] > main_d) main_d = clearance[j], main = r;
    }
    if (k_roots == 0) {  // a new peak
      basin[i] = b.Add(i, d);
      continue;
    }
    // Basins meeting here: the lower peak of each pair decides whether they are two rooms.
    for (int k = 0; k < k_roots; ++k)
      if (roots[k] != main && (!is_room(std::min(b.peak[roots[k]], b.peak[main]), d) ||
                               (d > door_half_cells && corridor_like(roots[k], d) &&
                                corridor_like(main, d))))
        b.Merge(roots[k], main);
    basin[i] = main;
    ++b.size[main];
  }

  // Small basins join the neighbour they share the longest border with (smallest first,
  // until none is left or a basin has no neighbour). Ties go to the basin whose seed
  // comes first in the grid. Basins only grow, so each round looks only at the cells
  // that were in a small basin the round before (in flood order, as all cells were).
  const auto by_seed = [&b](int p, int q) { return b.seed[p] < b.seed[q]; };
  using BySeed = std::map<int, int, decltype(by_seed)>;
  std::vector<int> small_cells;  // after the first round (which reads every free cell)
  for (bool changed = true, first = true; changed; first = false) {
    changed = false;
    std::map<int, BySeed, decltype(by_seed)> border(by_seed);  // small root -> neighbour root -> cells
    std::vector<int> still_small;
    for (const int i : first ? order : small_cells) {
      const int r = b.Find(basin[i]);
      if (b.size[r] >= min_cells) continue;
      still_small.push_back(i);
      int nb[4];
      const int n_nb = neighbours(i, nb);
      for (int k = 0; k < n_nb; ++k) {
        if (basin[nb[k]] < 0) continue;
        const int q = b.Find(basin[nb[k]]);
        if (q != r) ++border.try_emplace(r, by_seed).first->second[q];
      }
    }
    small_cells.swap(still_small);
    std::vector<std::array<int, 3>> small;  // (size, seed, root)
    for (const auto& [r, nbrs] : border) small.push_back({b.size[r], b.seed[r], r});
    std::sort(small.begin(), small.end());
    for (const auto& [sz, sd, r] : small) {
      if (b.Find(r) != r || b.size[r] >= min_cells) continue;
      int best = -1, best_len = 0;
      for (const auto& [q, len] : border.at(r))
        if (len > best_len && b.Find(q) != r) best = b.Find(q), best_len = len;
      if (best < 0) continue;
      b.Merge(r, best);
      changed = true;
    }
  }

  int next = 1;
  std::vector<int> label_of(b.parent.size(), 0);  // root -> label
  for (int i : order) {
    int& l = label_of[b.Find(basin[i])];
    if (l == 0) l = next++;
    basin[i] = l;
  }
  labels->setTo(0, *labels < 0);  // cells that are not free
  return next;
}

// The grid's cells x0 <= x < x0 + fw, y0 <= y < y0 + fh pooled f x f into the images
// the segmentation works on: free (explored, and not a bound: a wall of the high band, or
// with walls_only false any obstacle) and unexplored (neither explored nor an obstacle:
// the wall cells of a scan lie on the edge of its polygon, often just outside it, and
// are not unknown space). A pooled cell is explored if any of its cells is, a bound if
// any is.
struct Pooled {
  cv::Mat1b free, unexplored;
};
Pooled Pool(const OccupancyGrid& grid, int x0, int y0, int fw, int fh, int f, bool walls_only) {
  const int w = (fw + f - 1) / f, h = (fh + f - 1) / f;
  Pooled p{cv::Mat1b(h, w, static_cast<unsigned char>(0)),
           cv::Mat1b(h, w, static_cast<unsigned char>(1))};
  cv::Mat1b bound(h, w, static_cast<unsigned char>(0));
  for (int fy = 0; fy < fh; ++fy)
    for (int fx = 0; fx < fw; ++fx) {
      const std::uint8_t flags = grid.Flags(CellIndex{x0 + fx, y0 + fy});
      const bool explored = flags & OccupancyGrid::kExplored;
      const bool occupied = flags & OccupancyGrid::kOccupied, wall = flags & OccupancyGrid::kWall;
      const int x = fx / f, y = fy / f;
      if (explored || occupied || wall) p.unexplored(y, x) = 0;
      if (explored) p.free(y, x) = 255;
      if (walls_only ? wall : occupied) bound(y, x) = 1;
    }
  p.free.setTo(0, bound);
  return p;
}

// 1-3. The clearance of every free cell (its distance to the nearest non-free one), and
// its watershed with the options' thresholds (cells of `res`).
int Segment(const cv::Mat1b& free_mask, double res, const GridRoomsOptions& o, double door_m,
            double min_area_m2, cv::Mat1i* labels) {
  cv::Mat1f dist;
  cv::distanceTransform(free_mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  return Watershed(dist, free_mask, static_cast<float>(0.5 * door_m / res),
                   static_cast<float>(o.min_prominence_m / res), o.corridor_elongation,
                   static_cast<int>(std::ceil(min_area_m2 / (res * res))), labels);
}

}  // namespace

void GridRoomsOptions::Validate() const {
  RequireOption(door_width_m >= 0.0 && door_width_m <= 10.0, "grid_rooms.door_width_m",
                "must be in [0, 10] m (0 = rooms.doorway_m)");
  RequireOption(min_area_m2 >= 0.0 && min_area_m2 <= 1e4, "grid_rooms.min_area_m2",
                "must be in [0, 10000] m^2 (0 = rooms.min_area_m2)");
  RequireOption(min_new_fraction > 0.0 && min_new_fraction <= 1.0, "grid_rooms.min_new_fraction",
                "must be in (0, 1]");
  RequireOption(simplify_cells >= 0.0 && simplify_cells <= 10.0, "grid_rooms.simplify_cells",
                "must be in [0, 10]");
  RequireOption(min_prominence_m >= 0.0 && min_prominence_m <= 10.0, "grid_rooms.min_prominence_m",
                "must be in [0, 10] m (0 = doors only)");
  RequireOption(cell_m >= 0.01 && cell_m <= 1.0, "grid_rooms.cell_m", "must be in [0.01, 1] m");
  RequireOption(corridor_elongation >= 0.0 && corridor_elongation <= 1000.0,
                "grid_rooms.corridor_elongation", "must be in [0, 1000] (0 = off)");
  RequireOption(furniture_reach_m >= 0.0 && furniture_reach_m <= 5.0,
                "grid_rooms.furniture_reach_m", "must be in [0, 5] m (0 = no growing)");
  RequireOption(window_m >= 0.0 && window_m <= 1e4, "grid_rooms.window_m",
                "must be in [0, 10000] m (0 = the whole grid)");
  RequireOption(merge_min_elongation >= 0.0 && merge_min_elongation <= 100.0,
                "grid_rooms.merge_min_elongation", "must be in [0, 100] (0 = never merge)");
  RequireOption(merge_max_widening >= 0.0 && merge_max_widening <= 10.0,
                "grid_rooms.merge_max_widening", "must be in [0, 10]");
}

Eigen::AlignedBox2d GridRoomDetector::WindowAround(const Vec2& robot_world) const {
  if (options_.window_m <= 0.0) return Eigen::AlignedBox2d();
  return Eigen::AlignedBox2d(robot_world - Vec2::Constant(options_.window_m),
                             robot_world + Vec2::Constant(options_.window_m));
}

GridRoomDetector::GridRoomDetector(const GridRoomsOptions& options, const RoomsOptions& rooms)
    : options_(options), rooms_(rooms) {
  options_.Validate();
}

std::vector<Room> GridRoomDetector::Run(const OccupancyGrid& grid, const std::vector<Room>& known,
                                        bool closed_only,
                                        const Eigen::AlignedBox2d& window_world) const {
  std::vector<Room> out;
  if (!options_.enabled || grid.width() < 3 || grid.height() < 3) return out;
  const double door_m = DoorWidthM();
  const double min_area = MinAreaM2();
  // The cells looked at: the window's (clipped to the grid) or all of them; (x0, y0) is
  // its first cell of the grid.
  int x0 = 0, y0 = 0, fw = grid.width(), fh = grid.height();
  if (!window_world.isEmpty()) {
    const CellIndex lo = grid.ToCell(window_world.min()), hi = grid.ToCell(window_world.max());
    x0 = std::clamp(lo.ix, 0, grid.width());
    y0 = std::clamp(lo.iy, 0, grid.height());
    fw = std::clamp(hi.ix + 1, 0, grid.width()) - x0;
    fh = std::clamp(hi.iy + 1, 0, grid.height()) - y0;
  }
  // The images below have cells of cell_m (f x f cells of the grid, pooled: explored if
  // any is, a wall if any is, unexplored if none is explored, occupied or a wall).
  const int f = std::max(1, static_cast<int>(std::lround(options_.cell_m / grid.resolution_m())));
  const double res = grid.resolution_m() * f;
  const int w = (fw + f - 1) / f, h = (fh + f - 1) / f;
  if (w < 3 || h < 3) return out;
  const Vec2 origin = grid.origin_world() + grid.resolution_m() * Vec2(x0, y0);  // image (0, 0)
  const Pooled pooled = Pool(grid, x0, y0, fw, fh, f, options_.walls_only);
  const cv::Mat1b& free_mask = pooled.free;
  const cv::Mat1b& unexplored = pooled.unexplored;
  const cv::Mat1b known_mask = RoomMask(known, origin, res, w, h);  // cells of the known rooms

  cv::Mat1i labels;
  const int n_cores = Segment(free_mask, res, options_, door_m, min_area, &labels);
  if (n_cores <= 1) return out;
  const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};

  // 4. Per region: its cells, those outside the known rooms, and whether it is closed.
  std::vector<int> cells(n_cores, 0), new_cells(n_cores, 0);
  std::vector<char> open(n_cores, 0);
  std::vector<cv::Rect> box(n_cores);  // each region's bounding box, for work on it alone
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int l = labels(y, x);
      if (l <= 0) continue;
      box[l] = cells[l] == 0 ? cv::Rect(x, y, 1, 1) : (box[l] | cv::Rect(x, y, 1, 1));
      ++cells[l];
      new_cells[l] += known_mask(y, x) == 0;
      if (!open[l])
        for (int k = 0; k < 4; ++k) {
          const int nx = x + dx[k], ny = y + dy[k];
          // A frontier: unexplored space, or the edge of the grid or of the window.
          if (nx < 0 || ny < 0 || nx >= w || ny >= h || unexplored(ny, nx)) {
            open[l] = 1;
            break;
          }
        }
    }
  const double cell_area = res * res;
  for (int l = 1; l < n_cores; ++l) {
    if (closed_only && open[l]) continue;
    if (new_cells[l] * cell_area < min_area) continue;
    if (new_cells[l] < options_.min_new_fraction * cells[l]) continue;
    // Its cells outside the known rooms, in its own box (one pixel of border for the
    // outline); the outer contour closes the holes furniture leaves inside a room.
    const cv::Rect roi = (box[l] + cv::Size(2, 2) - cv::Point(1, 1)) & cv::Rect(0, 0, w, h);
    cv::Mat1b region = (labels(roi) == l) & (known_mask(roi) == 0);
    Room room;
    room.source = closed_only ? Room::Source::kGridClosed : Room::Source::kGridFinal;
    room.polygon = Outline(region, origin + res * Vec2(roi.x, roi.y), res, options_.simplify_cells);
    if (room.polygon.empty()) continue;
    room.area_m2 = std::abs(SignedArea(room.polygon));
    if (room.area_m2 < min_area) continue;
    for (const Vec2& v : room.polygon) room.bbox.extend(v);
    room.cuboid = Eigen::AlignedBox3d(
        Eigen::Vector3d(room.bbox.min().x(), room.bbox.min().y(), 0.0),
        Eigen::Vector3d(room.bbox.max().x(), room.bbox.max().y(), rooms_.wall_height_m));
    out.push_back(std::move(room));
  }
  return out;
}

void GridRoomDetector::GrowOverFurniture(const OccupancyGrid& grid, const std::vector<Room>& known,
                                         Room* room) const {
  if (!options_.enabled || options_.furniture_reach_m <= 0.0 || room->polygon.size() < 3 ||
      grid.width() == 0)
    return;
  const double res = grid.resolution_m();
  const int reach = static_cast<int>(std::ceil(options_.furniture_reach_m / res));
  // The room's box and the reach around it, in cells of the grid.
  Eigen::AlignedBox2d box;
  for (const Vec2& v : room->polygon) box.extend(v);
  const CellIndex lo = grid.ToCell(box.min()), hi = grid.ToCell(box.max());
  const int x0 = std::clamp(lo.ix - reach - 1, 0, grid.width()),
            y0 = std::clamp(lo.iy - reach - 1, 0, grid.height());
  const int x1 = std::clamp(hi.ix + reach + 2, 0, grid.width()),
            y1 = std::clamp(hi.iy + reach + 2, 0, grid.height());
  const int w = x1 - x0, h = y1 - y0;
  if (w < 3 || h < 3) return;
  const Vec2 origin = grid.origin_world() + res * Vec2(x0, y0);
  const std::vector<cv::Point> pts = ToPixels(room->polygon, origin, res);
  cv::Mat1b inside(h, w, static_cast<unsigned char>(0));
  cv::fillPoly(inside, std::vector<std::vector<cv::Point>>{pts}, 255);
  // Distance of every cell to the room (0 inside): a dilation by `reach` in O(cells).
  cv::Mat1f to_room;
  cv::distanceTransform(255 - inside, to_room, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  const cv::Mat1b others = RoomMask(known, origin, res, w, h);
  // The cells that are not explored free space (a door, a corridor, the next room are):
  // measured obstacles, and space no scan has seen.
  cv::Mat1b obstacle(h, w, static_cast<unsigned char>(0)), unseen(h, w, static_cast<unsigned char>(0));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::uint8_t f = grid.Flags(CellIndex{x0 + x, y0 + y});
      if (f & (OccupancyGrid::kOccupied | OccupancyGrid::kWall)) obstacle(y, x) = 255;
      else if (!(f & OccupancyGrid::kExplored)) unseen(y, x) = 255;
    }
  cv::Mat1b grown = inside.clone();
  int added = 0;
  auto near = [&](int x, int y) { return to_room(y, x) <= reach && !others(y, x); };
  // The obstacles within reach: the faces of the furniture (and the room's own walls).
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (!inside(y, x) && obstacle(y, x) && near(x, y)) grown(y, x) = 255, ++added;
  // Unseen space they enclose: a patch of it wholly within reach and in no other room
  // (the inside of a wardrobe; not the space beyond a wall or outside the building,
  // which reaches farther).
  cv::Mat1i patch, stats;
  cv::Mat1d centroids;
  const int patches = cv::connectedComponentsWithStats(unseen, patch, stats, centroids, 4);
  std::vector<char> enclosed(static_cast<std::size_t>(patches), 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int k = patch(y, x);
      if (k == 0) continue;
      if (!near(x, y) || x == 0 || y == 0 || x == w - 1 || y == h - 1)
        enclosed[static_cast<std::size_t>(k)] = 0;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (patch(y, x) > 0 && enclosed[static_cast<std::size_t>(patch(y, x))] && !inside(y, x))
        grown(y, x) = 255, ++added;
  // And what is not explored free within the room's convex hull: the space behind
  // furniture that stands away from the walls is seen from no side.
  std::vector<cv::Point> hull;
  cv::convexHull(pts, hull);
  cv::Mat1b hull_mask(h, w, static_cast<unsigned char>(0));
  cv::fillConvexPoly(hull_mask, hull, 255);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (!grown(y, x) && hull_mask(y, x) && (obstacle(y, x) || unseen(y, x)) && near(x, y))
        grown(y, x) = 255, ++added;
  if (added == 0) return;
  // Growing must not close the room around anything room-sized: a corridor that runs
  // around a block of rooms reaches their walls.
  if (EnclosesRoomSized(grown, MinAreaM2() / (res * res))) return;
  const Ring2 ring = Outline(grown, origin, res, options_.simplify_cells);
  if (ring.empty()) return;
  const double area = std::abs(SignedArea(ring));
  if (area < room->area_m2) return;  // the outline lost more than it gained
  SetRoomPolygon(ring, area, room);
}

int GridRoomDetector::RoomsInside(const OccupancyGrid& grid, const Ring2& loop,
                                  RoomsInsideMemo* memo) const {
  if (!options_.enabled || loop.size() < 3 || grid.width() < 3 || grid.height() < 3) return 1;
  Eigen::AlignedBox2d box;
  for (const Vec2& v : loop) box.extend(v);
  const CellIndex lo = grid.ToCell(box.min()), hi = grid.ToCell(box.max());
  const int x0 = std::clamp(lo.ix - 1, 0, grid.width()), y0 = std::clamp(lo.iy - 1, 0, grid.height());
  const int fw = std::clamp(hi.ix + 2, 0, grid.width()) - x0,
            fh = std::clamp(hi.iy + 2, 0, grid.height()) - y0;
  const int f = std::max(1, static_cast<int>(std::lround(options_.cell_m / grid.resolution_m())));
  const double res = grid.resolution_m() * f;
  const int w = (fw + f - 1) / f, h = (fh + f - 1) / f;
  if (w < 3 || h < 3) return 1;
  const Vec2 origin = grid.origin_world() + grid.resolution_m() * Vec2(x0, y0);
  // Free as Run pools it, and inside the loop.
  cv::Mat1b free_mask = Pool(grid, x0, y0, fw, fh, f, options_.walls_only).free;
  Room as_room;
  as_room.polygon = loop;
  free_mask.setTo(0, RoomMask({as_room}, origin, res, w, h) == 0);
  // The answer depends on the free cells inside the loop (and on where they lie): their
  // FNV-1a hash with the image's place and size.
  std::uint64_t fingerprint = 14695981039346656037ull;
  auto mix = [&fingerprint](const void* data, std::size_t bytes) {
    for (std::size_t i = 0; i < bytes; ++i) {
      fingerprint ^= static_cast<const unsigned char*>(data)[i];
      fingerprint *= 1099511628211ull;
    }
  };
  if (memo) {
    const int place[4] = {x0, y0, w, h};
    mix(place, sizeof(place));
    for (int y = 0; y < h; ++y) mix(free_mask.ptr(y), static_cast<std::size_t>(w));
    if (const auto it = memo->answers.find(fingerprint); it != memo->answers.end()) {
      ++memo->hits;
      return it->second;
    }
  }
  const double door_m = DoorWidthM();
  const double min_area = MinAreaM2();
  cv::Mat1i labels;
  const int n = Segment(free_mask, res, options_, door_m, min_area, &labels);
  std::vector<int> cells(static_cast<std::size_t>(std::max(n, 1)), 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (labels(y, x) > 0) ++cells[static_cast<std::size_t>(labels(y, x))];
  int rooms = 0;
  for (int l = 1; l < n; ++l) rooms += cells[static_cast<std::size_t>(l)] * res * res >= min_area;
  if (memo) {
    if (memo->answers.size() >= RoomsInsideMemo::kMaxAnswers) memo->answers.clear();
    memo->answers[fingerprint] = rooms;
  }
  return rooms;
}

std::vector<Room> GridRoomDetector::LeftoverRooms(const OccupancyGrid& grid,
                                                  const std::vector<Room>& known) const {
  std::vector<Room> out;
  const int w = grid.width(), h = grid.height();
  if (!options_.enabled || !options_.leftover_rooms || w < 3 || h < 3) return out;
  const double res = grid.resolution_m();
  const Vec2 origin = grid.origin_world();
  // Explored free cells (explored, not a wall) in none of the known rooms.
  cv::Mat1b left = RoomMask(known, origin, res, w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::uint8_t f = grid.Flags(CellIndex{x, y});
      left(y, x) = !left(y, x) && (f & OccupancyGrid::kExplored) && !(f & OccupancyGrid::kWall)
                       ? 255 : 0;
    }
  cv::Mat1f clearance;
  cv::distanceTransform(left, clearance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::Mat1i patch, stats;
  cv::Mat1d centroids;
  const int n = cv::connectedComponentsWithStats(left, patch, stats, centroids, 4);
  std::vector<float> peak(static_cast<std::size_t>(n), 0.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float& p = peak[static_cast<std::size_t>(patch(y, x))];
      p = std::max(p, clearance(y, x));
    }
  const double min_cells = MinAreaM2() / (res * res);
  // A passage the robot can drive (a cell its radius from the patch's edge), not a sliver
  // along a room's outline; no more than half a door.
  const float min_clearance = static_cast<float>(
      std::max(res, std::min(0.5 * DoorWidthM(), grid.options().robot_radius_m)) / res);
  for (int k = 1; k < n; ++k) {
    if (stats(k, cv::CC_STAT_AREA) < min_cells || peak[static_cast<std::size_t>(k)] < min_clearance)
      continue;  // a sliver along a room's edge, or a corner
    const cv::Rect roi = (cv::Rect(stats(k, cv::CC_STAT_LEFT), stats(k, cv::CC_STAT_TOP),
                                   stats(k, cv::CC_STAT_WIDTH), stats(k, cv::CC_STAT_HEIGHT)) +
                          cv::Size(2, 2) - cv::Point(1, 1)) &
                         cv::Rect(0, 0, w, h);
    const Ring2 ring = Outline(cv::Mat1b(patch(roi) == k), origin + res * Vec2(roi.x, roi.y), res,
                               options_.simplify_cells);
    const double area = ring.empty() ? 0.0 : std::abs(SignedArea(ring));
    if (area < MinAreaM2()) continue;
    Room room;
    room.source = Room::Source::kGridFinal;
    room.cuboid = Eigen::AlignedBox3d(Eigen::Vector3d::Zero(),
                                      Eigen::Vector3d(0.0, 0.0, rooms_.wall_height_m));
    SetRoomPolygon(ring, area, &room);
    out.push_back(std::move(room));
  }
  return out;
}

std::vector<RoomMerge> GridRoomDetector::CorridorStretches(const OccupancyGrid& grid,
                                                          const std::vector<Room>& rooms) const {
  std::vector<RoomMerge> out;
  const int gw = grid.width(), gh = grid.height();
  const double kappa = options_.merge_min_elongation, tau = options_.merge_max_widening;
  if (!options_.enabled || kappa <= 0.0 || rooms.size() < 2 || gw < 3 || gh < 3)
    return out;
  const int f = std::max(1, static_cast<int>(std::lround(options_.cell_m / grid.resolution_m())));
  const double res = grid.resolution_m() * f;
  const int w = (gw + f - 1) / f, h = (gh + f - 1) / f;
  const Vec2 origin = grid.origin_world();
  const cv::Mat1b free_mask = Pool(grid, 0, 0, gw, gh, f, options_.walls_only).free;
  cv::Mat1f clearance;
  cv::distanceTransform(free_mask, clearance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  // Which room each cell lies in (the last one drawn where two overlap), -1 in none.
  const int n_rooms = static_cast<int>(rooms.size());
  cv::Mat1i owner(h, w, -1);
  for (int r = 0; r < n_rooms; ++r) {
    if (rooms[r].merged_into >= 0 || rooms[r].polygon.size() < 3) continue;
    cv::fillPoly(owner, std::vector<std::vector<cv::Point>>{ToPixels(rooms[r].polygon, origin, res)}, r);
  }
  std::vector<int> free_cells(static_cast<std::size_t>(n_rooms), 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (owner(y, x) >= 0 && free_mask(y, x)) ++free_cells[static_cast<std::size_t>(owner(y, x))];
  // Whether pooled cell (x, y) holds a wall (with walls_only false, any obstacle).
  auto WallIn = [&](int x, int y) {
    for (int gy = y * f; gy < std::min(gh, (y + 1) * f); ++gy)
      for (int gx = x * f; gx < std::min(gw, (x + 1) * f); ++gx) {
        const std::uint8_t fl = grid.Flags(CellIndex{gx, gy});
        if (options_.walls_only ? (fl & OccupancyGrid::kWall) : (fl & OccupancyGrid::kOccupied))
          return true;
      }
    return false;
  };
  // Seams: the free cells of room a within 3 cells of room b along x or y (over free
  // cells in no room: the outlines of neighbours leave a gap), and b's of a.
  constexpr int kSeamCells = 3;
  std::map<std::pair<int, int>, std::vector<cv::Point>> seam_cells;  // per pair, a < b
  const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int a = owner(y, x);
      if (a < 0 || !free_mask(y, x)) continue;
      int touched[4] = {-1, -1, -1, -1};
      for (int k = 0; k < 4; ++k)
        for (int step = 1; step <= kSeamCells; ++step) {
          const int nx = x + step * dx[k], ny = y + step * dy[k];
          if (nx < 0 || ny < 0 || nx >= w || ny >= h || !free_mask(ny, nx)) break;
          const int b = owner(ny, nx);
          if (b == a) break;
          if (b < 0) continue;
          touched[k] = b;
          break;
        }
      std::sort(touched, touched + 4);
      for (int k = 0; k < 4; ++k)
        if (touched[k] >= 0 && (k == 0 || touched[k] != touched[k - 1]))
          seam_cells[{std::min(a, touched[k]), std::max(a, touched[k])}].emplace_back(x, y);
    }
  // Two rooms are stretches of one corridor when an opening between them (a connected
  // piece of their seam: two doors are two openings; its width is OpeningCells) is wider
  // than a door, spans each one's whole width
  // there (neither widens beyond it within the opening's width: a room open onto a
  // corridor is wider than the corridor next to it), and each covers
  // merge_min_elongation times the opening's width squared. (The widest door Algorithm 1
  // closes a loop across: the door width, or a gap between collinear walls.)
  const double door_cells = std::max(DoorWidthM(), rooms_.collinear_door_m) / res;
  std::vector<std::tuple<int, int, double>> joins;
  // An opening's length along the seam: the longer side of its box, or for a slanting one
  // (across a corridor's bend) the box's diagonal less the seam's thickness.
  auto OpeningCells = [](const cv::Rect& o) {
    return std::max<double>(std::max(o.width, o.height), std::hypot(o.width, o.height) - kSeamCells);
  };
  auto stretches_of_one_corridor = [&](int ra, int rb, const cv::Rect& opening) {
    const double width = OpeningCells(opening);
    if (width <= door_cells) return false;
    for (const int r : {ra, rb}) {
      if (free_cells[static_cast<std::size_t>(r)] < kappa * width * width) return false;
      const int reach = static_cast<int>(std::ceil(width));
      const cv::Rect near = (opening + cv::Size(2 * reach, 2 * reach) - cv::Point(reach, reach)) &
                            cv::Rect(0, 0, w, h);
      float peak = 0.0f;
      for (int y = near.y; y < near.y + near.height; ++y)
        for (int x = near.x; x < near.x + near.width; ++x)
          if (owner(y, x) == r) peak = std::max(peak, clearance(y, x));
      if (peak > 0.5 * width * (1.0 + tau)) return false;
    }
    return true;
  };
  for (const auto& [pair, cells] : seam_cells) {
    cv::Rect box(cells.front(), cv::Size(1, 1));
    for (const cv::Point& c : cells) box |= cv::Rect(c, cv::Size(1, 1));
    // Its cells, joined across what is neither free nor a wall (furniture standing in the
    // opening, space behind it no scan saw): a wall between two doors splits it.
    cv::Mat1b seam(box.size(), static_cast<unsigned char>(0));
    for (int y = 0; y < box.height; ++y)
      for (int x = 0; x < box.width; ++x)
        if (!free_mask(box.y + y, box.x + x) && !WallIn(box.x + x, box.y + y)) seam(y, x) = 255;
    for (const cv::Point& c : cells) seam(c - box.tl()) = 255;
    cv::Mat1i piece, stats;
    cv::Mat1d centroids;
    const int n_pieces = cv::connectedComponentsWithStats(seam, piece, stats, centroids, 8);
    std::vector<cv::Rect> opening_of(static_cast<std::size_t>(n_pieces));
    for (const cv::Point& c : cells) {
      cv::Rect& o = opening_of[static_cast<std::size_t>(piece(c - box.tl()))];
      o = o.empty() ? cv::Rect(c, cv::Size(1, 1)) : (o | cv::Rect(c, cv::Size(1, 1)));
    }
    double widest_m = 0.0;
    for (int k = 1; k < n_pieces; ++k) {
      const cv::Rect& opening = opening_of[static_cast<std::size_t>(k)];
      if (opening.empty()) continue;
      if (stretches_of_one_corridor(pair.first, pair.second, opening))
        widest_m = std::max(widest_m, OpeningCells(opening) * res);
    }
    if (widest_m > 0.0) joins.emplace_back(pair.first, pair.second, widest_m);
  }
  std::vector<int> parent(static_cast<std::size_t>(n_rooms));
  for (int r = 0; r < n_rooms; ++r) parent[static_cast<std::size_t>(r)] = r;
  auto find = [&parent](int i) {
    while (parent[static_cast<std::size_t>(i)] != i)
      i = parent[static_cast<std::size_t>(i)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    return i;
  };
  for (const auto& [a, b, width_m] : joins) parent[static_cast<std::size_t>(find(a))] = find(b);
  std::map<int, double> narrowest;  // per group's root: the narrowest opening that joined it
  for (const auto& [a, b, width_m] : joins) {
    auto [it, fresh] = narrowest.emplace(find(a), width_m);
    if (!fresh) it->second = std::min(it->second, width_m);
  }
  std::map<int, std::vector<int>> groups;  // per root: its rooms
  for (int r = 0; r < n_rooms; ++r)
    if (narrowest.count(find(r))) groups[find(r)].push_back(r);
  // The union of `members`' outlines, seams closed; none when it is not one outline or
  // would close around a block of rooms (a room's polygon has no holes).
  std::vector<char> member(static_cast<std::size_t>(n_rooms), 0);
  auto merged = [&](const std::vector<int>& members, RoomMerge* m) {
    std::fill(member.begin(), member.end(), 0);
    cv::Rect box;
    for (std::size_t i = 0; i < members.size(); ++i) {
      member[static_cast<std::size_t>(members[i])] = 1;
      for (const cv::Point& p : ToPixels(rooms[static_cast<std::size_t>(members[i])].polygon, origin, res)) {
        const cv::Rect b(p.x - kSeamCells, p.y - kSeamCells, 2 * kSeamCells + 1, 2 * kSeamCells + 1);
        box = box.empty() ? b : (box | b);
      }
    }
    box &= cv::Rect(0, 0, w, h);
    if (box.empty()) return false;
    cv::Mat1b mask(box.size(), static_cast<unsigned char>(0)), others(box.size(), static_cast<unsigned char>(0));
    for (int y = 0; y < box.height; ++y)
      for (int x = 0; x < box.width; ++x) {
        const int r = owner(box.y + y, box.x + x);
        if (r >= 0) (member[static_cast<std::size_t>(r)] ? mask : others)(y, x) = 255;
      }
    // (Outside the box is empty: OpenCV's default border would let the erosion keep the
    // dilation's band along the box's edge.) The closing fills the seams, not the
    // neighbours' cells.
    cv::morphologyEx(mask, mask, cv::MORPH_CLOSE,
                     cv::getStructuringElement(cv::MORPH_RECT,
                                               cv::Size(2 * kSeamCells + 1, 2 * kSeamCells + 1)),
                     cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    mask.setTo(0, others);
    if (EnclosesRoomSized(mask, MinAreaM2() / (res * res))) return false;
    m->polygon = Outline(mask, origin + res * Vec2(box.x, box.y), res, options_.simplify_cells);
    if (m->polygon.empty()) return false;
    m->area_m2 = std::abs(SignedArea(m->polygon));
    // The largest outline leaves out a piece of the union: not one room.
    return m->area_m2 >= 0.9 * cv::countNonZero(mask) * res * res;
  };
  for (auto& [root, members] : groups) {
    std::sort(members.begin(), members.end(), [&rooms](int a, int b) {
      return rooms[static_cast<std::size_t>(a)].id < rooms[static_cast<std::size_t>(b)].id;
    });
    RoomMerge m;
    m.opening_m = narrowest[root];
    if (merged(members, &m)) {
      m.rooms = members;
      out.push_back(std::move(m));
      continue;
    }
    // A corridor around a block of rooms: all of it but one stretch (the smallest that
    // opens the ring), so that one room does not close around the block.
    std::vector<int> by_area = members;
    std::sort(by_area.begin(), by_area.end(), [&free_cells](int a, int b) {
      return free_cells[static_cast<std::size_t>(a)] < free_cells[static_cast<std::size_t>(b)] ||
             (free_cells[static_cast<std::size_t>(a)] == free_cells[static_cast<std::size_t>(b)] && a < b);
    });
    constexpr std::size_t kMaxTries = 8;  // each try rasterises the group once
    for (std::size_t k = 0; k < by_area.size() && k < kMaxTries && members.size() > 2; ++k) {
      std::vector<int> rest;
      for (int r : members)
        if (r != by_area[k]) rest.push_back(r);
      if (!merged(rest, &m)) continue;
      m.rooms = rest;
      out.push_back(std::move(m));
      break;
    }
  }
  return out;
}

double GridRoomDetector::DoorWidthM() const {
  return options_.door_width_m > 0 ? options_.door_width_m : rooms_.doorway_m;
}

double GridRoomDetector::MinAreaM2() const {
  return options_.min_area_m2 > 0 ? options_.min_area_m2 : rooms_.min_area_m2;
}

double ExploredAreaOutsideRoomsM2(const OccupancyGrid& grid, const std::vector<Room>& rooms) {
  const int w = grid.width(), h = grid.height();
  if (w == 0 || h == 0) return 0.0;
  const double res = grid.resolution_m();
  const cv::Mat1b in_room = RoomMask(rooms, grid.origin_world(), res, w, h);
  long long outside = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const CellIndex c{x, y};
      outside += grid.Explored(c) && !grid.Wall(c) && !in_room(y, x);
    }
  return static_cast<double>(outside) * res * res;
}

}  // namespace roomex

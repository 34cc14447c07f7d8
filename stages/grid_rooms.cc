#include "stages/grid_rooms.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <deque>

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
  RequireOption(window_m >= 0.0 && window_m <= 1e4, "grid_rooms.window_m",
                "must be in [0, 10000] m (0 = the whole grid)");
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
  const double res = grid.resolution_m();
  const double door_m = options_.door_width_m > 0 ? options_.door_width_m : rooms_.doorway_m;
  const double min_area = options_.min_area_m2 > 0 ? options_.min_area_m2 : rooms_.min_area_m2;
  // The cells looked at: the window's (clipped to the grid) or all of them. Images below
  // are of the window; (x0, y0) is its first cell.
  int x0 = 0, y0 = 0, w = grid.width(), h = grid.height();
  const bool windowed = !window_world.isEmpty();
  if (windowed) {
    const CellIndex lo = grid.ToCell(window_world.min()), hi = grid.ToCell(window_world.max());
    x0 = std::clamp(lo.ix, 0, grid.width());
    y0 = std::clamp(lo.iy, 0, grid.height());
    w = std::clamp(hi.ix + 1, 0, grid.width()) - x0;
    h = std::clamp(hi.iy + 1, 0, grid.height()) - y0;
    if (w < 3 || h < 3) return out;
  }
  const Vec2 origin = grid.origin_world() + res * Vec2(x0, y0);  // of the window's cell (0, 0)

  cv::Mat1b free_mask(h, w, static_cast<unsigned char>(0));
  // Unknown: neither explored nor a measured obstacle (the wall cells of a scan lie on
  // the edge of its polygon, often just outside it: they are not unknown space).
  cv::Mat1b unexplored(h, w, static_cast<unsigned char>(0));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const CellIndex c{x0 + x, y0 + y};
      const bool explored = grid.Explored(c);
      unexplored(y, x) = explored || grid.Occupied(c) ? 0 : 1;
      free_mask(y, x) = explored && !grid.Occupied(c) ? 255 : 0;
    }
  // Cells of the known rooms (those reaching into the window).
  const Eigen::AlignedBox2d image_box(origin, origin + res * Vec2(w, h));
  cv::Mat1b known_mask(h, w, static_cast<unsigned char>(0));
  for (const Room& r : known) {
    if (!r.bbox.isEmpty() && !r.bbox.intersects(image_box)) continue;
    std::vector<cv::Point> pts;
    for (const Vec2& v : r.polygon) {
      const Vec2 p = (v - origin) / res;
      pts.emplace_back(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
    }
    if (pts.size() >= 3) cv::fillPoly(known_mask, std::vector<std::vector<cv::Point>>{pts}, 1);
  }

  // 1-2. Distance to the nearest non-free cell; cores farther than half a doorway.
  cv::Mat1f dist;
  cv::distanceTransform(free_mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  const float core_cells = static_cast<float>(0.5 * door_m / res);
  cv::Mat1b cores = dist > core_cells;
  cv::Mat1i labels;
  const int n_cores = cv::connectedComponents(cores, labels, 8, CV_32S);
  if (n_cores <= 1) return out;

  // 3. The wavefront: every free cell joins the core it is reached from first.
  std::deque<std::pair<int, int>> queue;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (labels(y, x) > 0) queue.emplace_back(x, y);
      else labels(y, x) = 0;
  const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
  while (!queue.empty()) {
    const auto [x, y] = queue.front();
    queue.pop_front();
    for (int k = 0; k < 4; ++k) {
      const int nx = x + dx[k], ny = y + dy[k];
      if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
      if (labels(ny, nx) != 0 || free_mask(ny, nx) == 0) continue;
      labels(ny, nx) = labels(y, x);
      queue.emplace_back(nx, ny);
    }
  }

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
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(region, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE, roi.tl());
    if (contours.empty()) continue;
    const auto largest = std::max_element(
        contours.begin(), contours.end(),
        [](const auto& a, const auto& b) { return cv::contourArea(a) < cv::contourArea(b); });
    std::vector<cv::Point> simple;
    cv::approxPolyDP(*largest, simple, options_.simplify_cells, true);
    if (simple.size() < 3) continue;
    Room room;
    room.source = closed_only ? Room::Source::kGridClosed : Room::Source::kGridFinal;
    for (const cv::Point& p : simple)
      room.polygon.push_back(origin + res * Vec2(p.x + 0.5, p.y + 0.5));
    if (SignedArea(room.polygon) < 0) std::reverse(room.polygon.begin(), room.polygon.end());
    room.area_m2 = std::abs(SignedArea(room.polygon));
    if (room.area_m2 < min_area || !IsSimple(room.polygon)) continue;
    for (const Vec2& v : room.polygon) room.bbox.extend(v);
    room.cuboid = Eigen::AlignedBox3d(
        Eigen::Vector3d(room.bbox.min().x(), room.bbox.min().y(), 0.0),
        Eigen::Vector3d(room.bbox.max().x(), room.bbox.max().y(), rooms_.wall_height_m));
    out.push_back(std::move(room));
  }
  return out;
}

}  // namespace roomex

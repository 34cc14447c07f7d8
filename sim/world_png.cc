// LoadFloorPlanPng: a 2D occupancy image (dark = occupied) extruded into a 3D world.
// Image row 0 is the top (largest y); pixel (r, c) has its centre at
// x = (c + 0.5) * resolution, y = (rows - 1 - r + 0.5) * resolution.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <filesystem>
#include <map>
#include <cstring>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "sim/world.h"

namespace roomex::sim {
namespace {

constexpr double kSlabThickness_m = 0.1;  // floor and ceiling slabs

void Validate(const std::string& path, const FloorPlanOptions& o) {
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(path + ": floor plan option " + what);
  };
  if (!(o.resolution_m > 0.0) || !std::isfinite(o.resolution_m)) fail("resolution_m must be > 0");
  if (!(o.wall_height_m > 0.0) || !std::isfinite(o.wall_height_m)) fail("wall_height_m must be > 0");
  if (o.free_threshold < 0 || o.free_threshold > 254) fail("free_threshold must be in [0, 254]");
  if (o.furniture_blobs) {
    if (!(o.furniture_height_m > 0.0) || o.furniture_height_m > o.wall_height_m) {
      fail("furniture_height_m must be in (0, wall_height_m]");
    }
    if (!(o.furniture_max_area_m2 >= 0.0)) fail("furniture_max_area_m2 must be >= 0");
  }
  if (!(o.start_clearance_m > 0.0) || !std::isfinite(o.start_clearance_m))
    fail("start_clearance_m must be > 0");
}

// Per pixel: 0 free, 1 wall, 2 furniture.
cv::Mat1b Classify(const cv::Mat1b& image, const FloorPlanOptions& o) {
  cv::Mat1b occupied = image <= o.free_threshold;  // 255 where occupied
  cv::Mat1b cls(image.size(), static_cast<uchar>(0));
  cls.setTo(1, occupied);
  if (!o.furniture_blobs) return cls;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(occupied, labels, stats, centroids, 8, CV_32S);
  int largest = -1;
  for (int i = 1; i < n; ++i) {
    if (largest < 0 || stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(largest, cv::CC_STAT_AREA)) {
      largest = i;
    }
  }
  const double pixel_area_m2 = o.resolution_m * o.resolution_m;
  std::vector<bool> furniture(static_cast<std::size_t>(n), false);
  for (int i = 1; i < n; ++i) {
    const int left = stats.at<int>(i, cv::CC_STAT_LEFT), top = stats.at<int>(i, cv::CC_STAT_TOP);
    const int w = stats.at<int>(i, cv::CC_STAT_WIDTH), h = stats.at<int>(i, cv::CC_STAT_HEIGHT);
    const bool touches_border =
        left == 0 || top == 0 || left + w == image.cols || top + h == image.rows;
    const double area_m2 = stats.at<int>(i, cv::CC_STAT_AREA) * pixel_area_m2;
    furniture[static_cast<std::size_t>(i)] =
        i != largest && !touches_border && area_m2 <= o.furniture_max_area_m2;
  }
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      if (furniture[static_cast<std::size_t>(labels.at<int>(r, c))]) cls(r, c) = 2;
    }
  }
  return cls;
}

// Boxes for runs of equal class in a row, merged over consecutive rows with the
// identical run.
void Extrude(const cv::Mat1b& cls, const FloorPlanOptions& o, TriangleMesh* mesh) {
  const double res = o.resolution_m;
  auto emit = [&](int c0, int c1, int cls_value, int r0, int r1) {  // rows [r0, r1)
    const double height_m = cls_value == 2 ? o.furniture_height_m : o.wall_height_m;
    const double x0 = c0 * res, x1 = c1 * res;
    const double y0 = (cls.rows - r1) * res, y1 = (cls.rows - r0) * res;
    // 12 triangles a box: stop at the world's triangle budget, not at the machine's
    // memory (a checkerboard of single pixels is millions of boxes).
    if (mesh->triangles.size() + 12 > kMaxWorldTriangles)
      throw std::runtime_error("the floor plan extrudes to more than " +
                               std::to_string(kMaxWorldTriangles) +
                               " triangles (too fine a pattern of walls and free space)");
    mesh->AddBox({0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * height_m},
                 {x1 - x0, y1 - y0, height_m}, 0.0);
  };
  using Run = std::tuple<int, int, int>;  // c0, c1 (exclusive), class
  std::map<Run, int> open;                // run -> first row
  for (int r = 0; r <= cls.rows; ++r) {
    std::map<Run, int> next;
    if (r < cls.rows) {
      for (int c = 0; c < cls.cols;) {
        const int v = cls(r, c);
        int e = c + 1;
        while (e < cls.cols && cls(r, e) == v) ++e;
        if (v != 0) {
          const Run run{c, e, v};
          auto it = open.find(run);
          next[run] = it == open.end() ? r : it->second;
          if (it != open.end()) open.erase(it);
        }
        c = e;
      }
    }
    for (const auto& [run, r0] : open) emit(std::get<0>(run), std::get<1>(run), std::get<2>(run), r0, r);
    open = std::move(next);
  }
}

// The free pixel farthest from obstacles in the largest free region (preferring regions
// that do not touch the image border, which in a floor plan is usually the outside), or
// with a random_start_seed a random pixel of that region with the start clearance.
Pose2 ChooseStart(const std::string& path, const cv::Mat1b& cls, const FloorPlanOptions& o) {
  const double res = o.resolution_m;
  cv::Mat1b free_mask = cls == 0;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(free_mask, labels, stats, centroids, 4, CV_32S);
  if (n <= 1) throw std::runtime_error(path + ": floor plan has no free pixels");
  int best = -1;
  bool best_inner = false;
  for (int i = 1; i < n; ++i) {
    const int left = stats.at<int>(i, cv::CC_STAT_LEFT), top = stats.at<int>(i, cv::CC_STAT_TOP);
    const int w = stats.at<int>(i, cv::CC_STAT_WIDTH), h = stats.at<int>(i, cv::CC_STAT_HEIGHT);
    const bool inner = !(left == 0 || top == 0 || left + w == cls.cols || top + h == cls.rows);
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (best < 0 || (inner && !best_inner) ||
        (inner == best_inner && area > stats.at<int>(best, cv::CC_STAT_AREA))) {
      best = i;
      best_inner = inner;
    }
  }
  cv::Mat1f dist;
  cv::distanceTransform(free_mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  // The distance maximum is often a plateau (a ridge along a corridor): among pixels
  // within 1e-3 px of the maximum, take the one nearest the region's centroid.
  float max_d = -1.0f;
  for (int r = 0; r < cls.rows; ++r) {
    for (int c = 0; c < cls.cols; ++c) {
      if (labels.at<int>(r, c) == best) max_d = std::max(max_d, dist(r, c));
    }
  }
  int best_r = -1, best_c = -1;
  if (o.random_start_seed != 0) {
    // Uniform over the pixels that qualify, without listing them: count, then draw the
    // k-th (std::mt19937's sequence is specified, so a seed gives the same start anywhere).
    const float min_d = static_cast<float>(o.start_clearance_m / res);
    auto qualifies = [&](int r, int c) { return labels.at<int>(r, c) == best && dist(r, c) >= min_d; };
    long count = 0;
    for (int r = 0; r < cls.rows; ++r)
      for (int c = 0; c < cls.cols; ++c) count += qualifies(r, c);
    if (count == 0)
      throw std::runtime_error(path + ": no free pixel has the start clearance of " +
                               std::to_string(o.start_clearance_m) + " m");
    std::mt19937 rng(o.random_start_seed);
    long k = static_cast<long>(rng() % static_cast<unsigned long>(count));
    for (int r = 0; r < cls.rows && best_r < 0; ++r)
      for (int c = 0; c < cls.cols; ++c)
        if (qualifies(r, c) && k-- == 0) {
          best_r = r;
          best_c = c;
          break;
        }
  }
  const double cx = centroids.at<double>(best, 0), cy = centroids.at<double>(best, 1);
  double best_d2 = std::numeric_limits<double>::infinity();
  const bool drawn = best_r >= 0;
  for (int r = 0; r < cls.rows && !drawn; ++r) {
    for (int c = 0; c < cls.cols; ++c) {
      if (labels.at<int>(r, c) != best || dist(r, c) < max_d - 1e-3f) continue;
      const double d2 = (c - cx) * (c - cx) + (r - cy) * (r - cy);
      if (d2 < best_d2) {
        best_d2 = d2;
        best_r = r;
        best_c = c;
      }
    }
  }
  Pose2 start;
  start.x_m = (best_c + 0.5) * res;
  start.y_m = (cls.rows - 1 - best_r + 0.5) * res;
  start.yaw_rad = 0.0;
  return start;
}

}  // namespace

World LoadFloorPlanPng(const std::string& path, const FloorPlanOptions& options) {
  Validate(path, options);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw std::runtime_error(path + ": floor plan image does not exist or is not a file");
  }
  // The PNG signature and the IHDR's size before anything is decoded: a 1 MB file can
  // declare 32000 x 32000 pixels, and a BMP named .png is not a floor plan.
  {
    unsigned char head[24] = {0};
    std::ifstream in(path, std::ios::binary);
    in.read(reinterpret_cast<char*>(head), sizeof(head));
    static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (in.gcount() < 24 || std::memcmp(head, kSignature, 8) != 0 ||
        std::memcmp(head + 12, "IHDR", 4) != 0)
      throw std::runtime_error(path + ": not a PNG file (no PNG signature and IHDR header)");
    auto be32 = [&head](int at) {
      return (static_cast<std::uint32_t>(head[at]) << 24) | (static_cast<std::uint32_t>(head[at + 1]) << 16) |
             (static_cast<std::uint32_t>(head[at + 2]) << 8) | static_cast<std::uint32_t>(head[at + 3]);
    };
    const double w = be32(16), h = be32(20);
    if (w * h > kMaxFloorPlanPixels)
      throw std::runtime_error(path + ": the floor plan declares " + std::to_string(be32(16)) +
                               " x " + std::to_string(be32(20)) + " pixels, more than the " +
                               std::to_string(static_cast<long long>(kMaxFloorPlanPixels)) +
                               " a floor plan may have");
    if (w < 2 || h < 2)
      throw std::runtime_error(path + ": a floor plan of " + std::to_string(be32(16)) + " x " +
                               std::to_string(be32(20)) + " pixels has nothing to explore");
  }
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot read the floor plan image: " + e.what());
  }
  if (image.empty()) {
    throw std::runtime_error(path + ": cannot read the floor plan image (not a PNG, or empty)");
  }
  if (image.type() != CV_8UC1) {
    throw std::runtime_error(path + ": floor plan image must be 8-bit grayscale");
  }
  const cv::Mat1b cls = Classify(image, options);

  World world;
  world.name = std::filesystem::path(path).stem().string();
  world.wall_height_m = options.wall_height_m;
  try {
    Extrude(cls, options, &world.mesh);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  if (options.floor_and_ceiling) {
    const double w_m = image.cols * options.resolution_m, h_m = image.rows * options.resolution_m;
    world.mesh.AddBox({0.5 * w_m, 0.5 * h_m, -0.5 * kSlabThickness_m}, {w_m, h_m, kSlabThickness_m}, 0.0);
    world.mesh.AddBox({0.5 * w_m, 0.5 * h_m, options.wall_height_m + 0.5 * kSlabThickness_m},
                      {w_m, h_m, kSlabThickness_m}, 0.0);
  }
  world.start = ChooseStart(path, cls, options);
  return world;
}

}  // namespace roomex::sim

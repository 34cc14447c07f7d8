// The coverage figure (sim/coverage_figure.h), drawn with OpenCV.
#include "sim/coverage_figure.h"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/ground_truth.h"
#include "stages/grid.h"

namespace roomex::sim {

void CoverageFigureOptions::Validate() const {
  RequireOption(std::isfinite(pixel_m) && pixel_m >= 0.005 && pixel_m <= 10.0,
                "coverage_figure.pixel_m", "must be in [0.005, 10]");
  RequireOption(std::isfinite(margin_m) && margin_m >= 0.0 && margin_m <= 100.0,
                "coverage_figure.margin_m", "must be in [0, 100]");
  RequireOption(std::isfinite(wall_z_m), "coverage_figure.wall_z_m", "must be finite");
}

void WriteCoverageFigure(const std::string& path, const World& world,
                         const SurfaceSamples& samples, const std::vector<std::uint8_t>& covered,
                         const std::vector<Vec2>& marks, const std::vector<std::uint8_t>& seeable,
                         const CoverageFigureOptions& options) {
  options.Validate();
  if (covered.size() != samples.size())
    throw std::invalid_argument(path + ": coverage figure: " + std::to_string(covered.size()) +
                                " covered flags for " + std::to_string(samples.size()) + " samples");
  if (!seeable.empty() && seeable.size() != samples.size())
    throw std::invalid_argument(path + ": coverage figure: " + std::to_string(seeable.size()) +
                                " seeable flags for " + std::to_string(samples.size()) + " samples");
  Eigen::AlignedBox2d box;
  const Eigen::AlignedBox3d mesh_box = world.mesh.Bounds();
  if (!mesh_box.isEmpty() && mesh_box.min().allFinite() && mesh_box.max().allFinite()) {
    box.extend(mesh_box.min().head<2>());
    box.extend(mesh_box.max().head<2>());
  }
  for (const Eigen::Vector3f& p : samples.points) box.extend(p.head<2>().cast<double>());
  if (box.isEmpty()) box.extend(Vec2::Zero());
  box.min() -= Vec2::Constant(options.margin_m);
  box.max() += Vec2::Constant(options.margin_m);
  const Vec2 ext = box.sizes().cwiseMax(Vec2::Constant(1.0));
  const double pix = std::max({options.pixel_m, ext.x() / 8000.0, ext.y() / 8000.0});
  const int w = static_cast<int>(std::ceil(ext.x() / pix));
  const int h = static_cast<int>(std::ceil(ext.y() / pix));
  constexpr int kCaption = 22;
  cv::Mat3b canvas(h + kCaption, w, cv::Vec3b(255, 255, 255));
  auto to_pixel = [&](const Vec2& p) {
    return cv::Point(static_cast<int>(std::floor((p.x() - box.min().x()) / pix)),
                     kCaption + static_cast<int>(std::floor((box.max().y() - p.y()) / pix)));
  };
  auto inside = [&](const cv::Point& q) {
    return q.x >= 0 && q.x < w && q.y >= kCaption && q.y < kCaption + h;
  };
  // Samples: per pixel, the share missed, counted over the pixel and its 8 neighbours
  // (a pixel holds only a few samples).
  std::vector<int> total(static_cast<std::size_t>(w) * h, 0), missed(total.size(), 0);
  std::size_t n_drawn = 0, n_covered = 0;
  const float z_lo = -0.01f, z_hi = static_cast<float>(world.wall_height_m) + 0.01f;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!seeable.empty() && !seeable[i]) continue;
    const float z = samples.points[i].z();
    if (options.between_floor_and_ceiling && (z < z_lo || z > z_hi)) continue;
    ++n_drawn;
    n_covered += covered[i] ? 1 : 0;
    const cv::Point q = to_pixel(samples.points[i].head<2>().cast<double>());
    if (!inside(q)) continue;
    const std::size_t k = static_cast<std::size_t>(q.y - kCaption) * w + q.x;
    ++total[k];
    missed[k] += covered[i] ? 0 : 1;
  }
  const cv::Vec3f green(120, 200, 120), red(40, 40, 225);  // BGR
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      int t = 0, m = 0;
      for (int dr = std::max(0, r - 1); dr <= std::min(h - 1, r + 1); ++dr)
        for (int dc = std::max(0, c - 1); dc <= std::min(w - 1, c + 1); ++dc) {
          const std::size_t k = static_cast<std::size_t>(dr) * w + dc;
          t += total[k];
          m += missed[k];
        }
      if (t == 0) continue;
      const float f = std::min(1.0f, 2.0f * m / static_cast<float>(t));
      const cv::Vec3f col = (1.0f - f) * green + f * red;
      canvas(kCaption + r, c) = cv::Vec3b(static_cast<uchar>(col[0]), static_cast<uchar>(col[1]),
                                          static_cast<uchar>(col[2]));
    }
  // Walls on top: the mesh's cross-section at wall_z_m.
  if (!world.mesh.triangles.empty() && !mesh_box.isEmpty() && mesh_box.min().allFinite() &&
      mesh_box.max().allFinite()) {
    GridOptions go;
    go.resolution_m = std::clamp(pix, 0.005, 1.0);
    go.robot_radius_m = 0.0;
    go.max_cells = 2e8;  // a raster of the true world, bounded by the world's own budget
    go.margin_m = 0.0;
    const OccupancyGrid walls =
        RasterizeBand(world.mesh, options.wall_z_m - 0.025, options.wall_z_m + 0.025, go);
    for (int cy = 0; cy < walls.height(); ++cy)
      for (int cx = 0; cx < walls.width(); ++cx)
        if (walls.Occupied({cx, cy})) {
          const cv::Point q = to_pixel(walls.ToWorld({cx, cy}));
          if (inside(q)) canvas(q) = cv::Vec3b(70, 70, 70);
        }
  }
  const int radius = std::max(2, static_cast<int>(std::lround(0.08 / pix)));
  for (const Vec2& m : marks) {
    if (!m.allFinite()) continue;
    const cv::Point q = to_pixel(m);
    if (inside(q)) cv::circle(canvas, q, radius, cv::Scalar(200, 90, 0), cv::FILLED, cv::LINE_AA);
  }
  char caption[160];
  std::snprintf(caption, sizeof caption, "%s: %.1f%% of %zu%s samples covered (red = missed)",
                world.name.c_str(), n_drawn ? 100.0 * n_covered / n_drawn : 0.0, n_drawn,
                seeable.empty() ? "" : " seeable");
  cv::putText(canvas, caption, cv::Point(4, 16), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  bool ok = false;
  try {
    ok = cv::imwrite(path, canvas);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot write the coverage figure: " + e.what());
  }
  if (!ok) throw std::runtime_error(path + ": cannot write the coverage figure");
}

}  // namespace roomex::sim

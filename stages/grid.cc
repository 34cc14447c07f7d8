#include "stages/grid.h"

#include "stages/types.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace roomex {
namespace {
// Squared Euclidean distance transform of one row or column (Felzenszwalb and
// Huttenlocher 2012). `f` holds 0 at obstacles and kFar elsewhere.
constexpr double kFar = 1e18;
void Edt1d(const std::vector<double>& f, int n, std::vector<double>* d, std::vector<int>* v,
           std::vector<double>* z) {
  int k = 0;
  (*v)[0] = 0;
  (*z)[0] = -std::numeric_limits<double>::infinity();
  (*z)[1] = std::numeric_limits<double>::infinity();
  for (int q = 1; q < n; ++q) {
    double s;
    while (true) {
      const int p = (*v)[k];
      s = ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * (q - p));
      if (s <= (*z)[k] && k > 0) {
        --k;
        continue;
      }
      break;
    }
    ++k;
    (*v)[k] = q;
    (*z)[k] = s;
    (*z)[k + 1] = std::numeric_limits<double>::infinity();
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while ((*z)[k + 1] < q) ++k;
    const int p = (*v)[k];
    (*d)[q] = double(q - p) * (q - p) + f[p];
  }
}
}  // namespace

void GridOptions::Validate() const {
  RequireOption(resolution_m >= 0.005 && resolution_m <= 1.0, "grid.resolution_m",
                "must be in [0.005, 1] m");
  RequireOption(robot_radius_m >= 0.0 && robot_radius_m < 5.0, "grid.robot_radius_m", "must be in [0, 5)");
  RequireOption(margin_m >= 0.0 && margin_m <= 20.0, "grid.margin_m", "must be in [0, 20] m");
  RequireOption(max_cells >= 1e4 && max_cells <= 2e8, "grid.max_cells",
                "must be in [1e4, 2e8] (about 20 bytes a cell)");
  RequireOption(clearance_tolerance_m >= 0.0 && clearance_tolerance_m < 1.0, "grid.clearance_tolerance_m",
          "must be in [0, 1)");
  RequireOption(clearance_cap_m > robot_radius_m + resolution_m && clearance_cap_m <= 20.0,
                "grid.clearance_cap_m", "must exceed grid.robot_radius_m by a cell, and be at most 20 m");
}

void OccupancyGrid::CellRect::Extend(int x, int y) {
  if (Empty()) {
    *this = {x, y, x + 1, y + 1};
    return;
  }
  x0 = std::min(x0, x);
  y0 = std::min(y0, y);
  x1 = std::max(x1, x + 1);
  y1 = std::max(y1, y + 1);
}

void OccupancyGrid::Changed(std::uint8_t old_flags, std::uint8_t new_flags, int ix, int iy) {
  if ((new_flags & kOccupied) && !(old_flags & kOccupied)) new_occupied_.Extend(ix, iy);
  if ((new_flags & kExplored) && !(old_flags & kExplored)) new_explored_.Extend(ix, iy);
}

OccupancyGrid::OccupancyGrid(const GridOptions& options) : options_(options) {
  options_.Validate();
}

void OccupancyGrid::SetFlag(const CellIndex& c, std::uint8_t flag) {
  if (!Inside(c)) return;
  std::uint8_t& f = flags_[Index(c)];
  Changed(f, f | flag, c.ix, c.iy);
  f |= flag;
}
std::size_t OccupancyGrid::CountFlag(std::uint8_t flag) const {
  return static_cast<std::size_t>(
      std::count_if(flags_.begin(), flags_.end(), [flag](std::uint8_t f) { return f & flag; }));
}

void OccupancyGrid::Resize(const Vec2& min_world, const Vec2& max_world) {
  EnsureContains(min_world, max_world);
}

double OccupancyGrid::CellsToContain(const Vec2& lo, const Vec2& hi) const {
  const double res = options_.resolution_m;
  Vec2 new_lo = lo - Vec2::Constant(options_.margin_m);
  Vec2 new_hi = hi + Vec2::Constant(options_.margin_m);
  if (width_ > 0) {
    new_lo = new_lo.cwiseMin(origin_);
    new_hi = new_hi.cwiseMax(origin_ + res * Vec2(width_, height_));
  }
  const double cells = std::ceil((new_hi.x() - new_lo.x()) / res + 1) *
                       std::ceil((new_hi.y() - new_lo.y()) / res + 1);
  return std::isfinite(cells) ? cells : std::numeric_limits<double>::infinity();
}

void OccupancyGrid::EnsureContains(const Vec2& lo, const Vec2& hi) {
  const double res = options_.resolution_m;
  if (width_ > 0) {
    const Vec2 top = origin_ + res * Vec2(width_, height_);
    if (lo.x() >= origin_.x() && lo.y() >= origin_.y() && hi.x() < top.x() && hi.y() < top.y())
      return;
  }
  const double needed_cells = CellsToContain(lo, hi);
  if (!(needed_cells <= options_.max_cells))
    throw std::length_error("grid: growing to contain [" + std::to_string(lo.x()) + ", " +
                            std::to_string(lo.y()) + "] .. [" + std::to_string(hi.x()) + ", " +
                            std::to_string(hi.y()) + "] m needs " + std::to_string(needed_cells) +
                            " cells, more than grid.max_cells = " +
                            std::to_string(options_.max_cells));
  Vec2 new_lo = lo - Vec2::Constant(options_.margin_m);
  Vec2 new_hi = hi + Vec2::Constant(options_.margin_m);
  if (width_ > 0) {
    new_lo = new_lo.cwiseMin(origin_);
    new_hi = new_hi.cwiseMax(origin_ + res * Vec2(width_, height_));
    // Keep cells aligned with the old grid.
    new_lo = origin_ - res * ((origin_ - new_lo) / res).array().ceil().matrix();
  }
  const int w = static_cast<int>(std::ceil((new_hi.x() - new_lo.x()) / res));
  const int h = static_cast<int>(std::ceil((new_hi.y() - new_lo.y()) / res));
  const std::size_t cells = static_cast<std::size_t>(w) * h;
  std::vector<std::uint8_t> flags(cells, 0);
  std::vector<float> clearance;
  std::vector<std::uint8_t> traversable;
  int dx = 0, dy = 0;
  const bool keep_layers = width_ > 0 && layers_valid_;
  if (keep_layers) {
    clearance.assign(cells, static_cast<float>(options_.clearance_cap_m));
    traversable.assign(cells, 0);
  }
  if (width_ > 0) {
    dx = static_cast<int>(std::lround((origin_.x() - new_lo.x()) / res));
    dy = static_cast<int>(std::lround((origin_.y() - new_lo.y()) / res));
    for (int y = 0; y < height_; ++y) {
      const std::size_t from = static_cast<std::size_t>(y) * width_;
      const std::size_t to = static_cast<std::size_t>(y + dy) * w + dx;
      std::copy(flags_.begin() + from, flags_.begin() + from + width_, flags.begin() + to);
      if (!keep_layers) continue;
      std::copy(clearance_m_.begin() + from, clearance_m_.begin() + from + width_,
                clearance.begin() + to);
      std::copy(traversable_.begin() + from, traversable_.begin() + from + width_,
                traversable.begin() + to);
    }
  }
  // The layers of the old cells stay valid (the new cells hold no obstacle); the new
  // cells' clearance is computed at the next update.
  auto shift = [dx, dy](CellRect* r) {
    if (!r->Empty()) *r = {r->x0 + dx, r->y0 + dy, r->x1 + dx, r->y1 + dy};
  };
  shift(&new_occupied_);
  shift(&new_explored_);
  for (CellRect& r : new_cells_) shift(&r);
  if (keep_layers) {
    const int ox1 = dx + width_, oy1 = dy + height_;
    for (const CellRect& r : {CellRect{0, 0, dx, h}, CellRect{ox1, 0, w, h},
                              CellRect{dx, 0, ox1, dy}, CellRect{dx, oy1, ox1, h}})
      if (!r.Empty()) new_cells_.push_back(r);
  }
  origin_ = new_lo;
  width_ = w;
  height_ = h;
  flags_ = std::move(flags);
  clearance_m_ = std::move(clearance);
  traversable_ = std::move(traversable);
  layers_valid_ = keep_layers;
}

double OccupancyGrid::RequiredClearanceM() const {
  return std::max(0.0, options_.robot_radius_m - options_.clearance_tolerance_m);
}

template <typename CellFn>
void OccupancyGrid::ForEachCellInside(const std::vector<Ring2>& rings, CellFn&& fn) const {
  Eigen::AlignedBox2d box;
  for (const auto& r : rings)
    for (const auto& v : r) box.extend(v);
  if (box.isEmpty() || width_ == 0 || height_ == 0) return;
  const double res = options_.resolution_m;
  const int y0 = std::max(0, ToCell(box.min()).iy);
  const int y1 = std::min(height_ - 1, ToCell(box.max()).iy);
  std::vector<double> xs;
  for (int iy = y0; iy <= y1; ++iy) {
    const double yc = origin_.y() + (iy + 0.5) * res;
    xs.clear();
    for (const auto& r : rings) {
      for (std::size_t i = 0; i < r.size(); ++i) {
        const Vec2& a = r[i];
        const Vec2& b = r[(i + 1) % r.size()];
        if ((a.y() <= yc) == (b.y() <= yc)) continue;
        xs.push_back(a.x() + (yc - a.y()) / (b.y() - a.y()) * (b.x() - a.x()));
      }
    }
    std::sort(xs.begin(), xs.end());
    for (std::size_t i = 0; i + 1 < xs.size(); i += 2) {
      const int x0 = std::max(0, static_cast<int>(std::ceil((xs[i] - origin_.x()) / res - 0.5)));
      const int x1 =
          std::min(width_ - 1, static_cast<int>(std::floor((xs[i + 1] - origin_.x()) / res - 0.5)));
      for (int ix = x0; ix <= x1; ++ix) fn(ix, iy);
    }
  }
}

void OccupancyGrid::MarkExplored(const std::vector<Ring2>& rings) {
  Eigen::AlignedBox2d box;
  for (const auto& r : rings)
    for (const auto& v : r) box.extend(v);
  if (box.isEmpty()) return;
  EnsureContains(box.min(), box.max());
  ForEachCellInside(rings, [this](int ix, int iy) {
    std::uint8_t& f = flags_[static_cast<std::size_t>(iy) * width_ + ix];
    Changed(f, f | kExplored, ix, iy);
    f |= kExplored;
  });
}

double OccupancyGrid::ExploredAreaInsideM2(const Ring2& ring) const {
  std::size_t cells = 0;
  ForEachCellInside({ring}, [&](int ix, int iy) {
    cells += (flags_[static_cast<std::size_t>(iy) * width_ + ix] & kExplored) != 0;
  });
  return static_cast<double>(cells) * options_.resolution_m * options_.resolution_m;
}

void OccupancyGrid::MarkOccupied(const std::vector<Vec2>& points) {
  if (points.empty()) return;
  Eigen::AlignedBox2d box;
  for (const auto& p : points) box.extend(p);
  EnsureContains(box.min(), box.max());
  for (const auto& p : points) SetFlag(ToCell(p), kOccupied);
}

void OccupancyGrid::MarkWalls(const std::vector<Vec2>& points) {
  // The grid does not grow for them (a wall beyond the explored map means nothing yet,
  // and the planner's layers stay valid).
  for (const auto& p : points)
    if (Inside(ToCell(p))) flags_[Index(ToCell(p))] |= kWall;
}

void OccupancyGrid::UpdateTraversable(bool require_explored) {
  const std::size_t cells = static_cast<std::size_t>(width_) * height_;
  last_update_cells_ = 0;
  if (!layers_valid_ || require_explored != last_require_explored_ ||
      clearance_m_.size() != cells) {
    clearance_m_.assign(cells, static_cast<float>(options_.clearance_cap_m));
    traversable_.assign(cells, 0);
    layers_valid_ = true;
    last_require_explored_ = require_explored;
    new_cells_.clear();
    new_occupied_ = new_explored_ = CellRect{};
    RecomputeClearance({0, 0, width_, height_});
    return;
  }
  for (const CellRect& r : new_cells_) RecomputeClearance(r);
  new_cells_.clear();
  if (!new_occupied_.Empty()) {
    // A new obstacle changes the clearance only of cells within the cap of it.
    const int reach = static_cast<int>(std::ceil(options_.clearance_cap_m / options_.resolution_m));
    RecomputeClearance({std::max(0, new_occupied_.x0 - reach), std::max(0, new_occupied_.y0 - reach),
                        std::min(width_, new_occupied_.x1 + reach),
                        std::min(height_, new_occupied_.y1 + reach)});
  }
  if (!new_explored_.Empty()) RecomputeTraversable(new_explored_);
  new_occupied_ = new_explored_ = CellRect{};
}

void OccupancyGrid::RecomputeClearance(const CellRect& r) {
  if (r.Empty()) return;
  // The obstacles that can be nearer than the cap to a cell of r lie in r grown by it.
  const double res = options_.resolution_m;
  const int reach = static_cast<int>(std::ceil(options_.clearance_cap_m / res));
  const int wx0 = std::max(0, r.x0 - reach), wy0 = std::max(0, r.y0 - reach);
  const int wx1 = std::min(width_, r.x1 + reach), wy1 = std::min(height_, r.y1 + reach);
  const int w = wx1 - wx0, h = wy1 - wy0;
  std::vector<double> sq(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      sq[static_cast<std::size_t>(y) * w + x] =
          (flags_[Index({wx0 + x, wy0 + y})] & kOccupied) ? 0.0 : kFar;
  const int m = std::max(w, h);
  std::vector<double> f(m), d(m), z(m + 1);
  std::vector<int> v(m);
  for (int x = 0; x < w; ++x) {  // columns
    for (int y = 0; y < h; ++y) f[y] = sq[static_cast<std::size_t>(y) * w + x];
    Edt1d(f, h, &d, &v, &z);
    for (int y = 0; y < h; ++y) sq[static_cast<std::size_t>(y) * w + x] = d[y];
  }
  for (int y = r.y0 - wy0; y < r.y1 - wy0; ++y) {  // rows: only those of r are needed
    for (int x = 0; x < w; ++x) f[x] = sq[static_cast<std::size_t>(y) * w + x];
    Edt1d(f, w, &d, &v, &z);
    for (int x = 0; x < w; ++x) sq[static_cast<std::size_t>(y) * w + x] = d[x];
  }
  const double cap = options_.clearance_cap_m;
  for (int y = r.y0; y < r.y1; ++y)
    for (int x = r.x0; x < r.x1; ++x) {
      const double s2 = sq[static_cast<std::size_t>(y - wy0) * w + (x - wx0)];
      clearance_m_[Index({x, y})] =
          static_cast<float>(s2 >= 0.5 * kFar ? cap : std::min(cap, std::sqrt(s2) * res));
    }
  last_update_cells_ += static_cast<std::size_t>(w) * h;
  RecomputeTraversable(r);
}

void OccupancyGrid::RecomputeTraversable(const CellRect& r) {
  const double needed = RequiredClearanceM();
  for (int y = r.y0; y < r.y1; ++y)
    for (int x = r.x0; x < r.x1; ++x) {
      const std::size_t i = Index({x, y});
      const bool known = !last_require_explored_ || (flags_[i] & kExplored);
      traversable_[i] = known && !(flags_[i] & kOccupied) && clearance_m_[i] > needed;
    }
}

}  // namespace roomex

#include "stages/plan.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>
#include <stdexcept>

namespace roomex {
namespace {
constexpr float kInfF = std::numeric_limits<float>::infinity();
constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
constexpr double kCost[8] = {1, 1, 1, 1, M_SQRT2, M_SQRT2, M_SQRT2, M_SQRT2};

// The traversable cell nearest to `p` within `snap_m`, or false.
bool SnapToTraversable(const OccupancyGrid& g, const Vec2& p, double snap_m, CellIndex* out) {
  const CellIndex c = g.ToCell(p);
  if (g.Traversable(c)) {
    *out = c;
    return true;
  }
  const int r = static_cast<int>(std::ceil(snap_m / g.resolution_m()));
  double best = std::numeric_limits<double>::infinity();
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) {
      const CellIndex n{c.ix + dx, c.iy + dy};
      const double d = std::hypot(dx, dy) * g.resolution_m();
      if (d <= snap_m && d < best && g.Traversable(n)) {
        best = d;
        *out = n;
      }
    }
  return std::isfinite(best);
}

// The nearest traversable cell reachable from `p` over explored cells that are not
// occupied (the inflation ignored), within a path of `escape_m`; its path length in
// `*len_m`.
bool EscapeToTraversable(const OccupancyGrid& g, const Vec2& p, double escape_m, CellIndex* out,
                         double* len_m) {
  const CellIndex c = g.ToCell(p);
  // Never out of an obstacle itself (that would walk through a wall).
  if (!g.Inside(c) || g.Occupied(c) || escape_m <= 0) return false;
  const double res = g.resolution_m();
  const int r = static_cast<int>(std::ceil(escape_m / res)) + 1;
  const int side = 2 * r + 1;
  std::vector<double> dist(static_cast<std::size_t>(side) * side,
                           std::numeric_limits<double>::infinity());
  auto local = [&](const CellIndex& n) {
    return static_cast<std::size_t>(n.iy - c.iy + r) * side + (n.ix - c.ix + r);
  };
  using Item = std::pair<double, CellIndex>;
  auto cmp = [](const Item& a, const Item& b) { return a.first > b.first; };
  std::priority_queue<Item, std::vector<Item>, decltype(cmp)> open(cmp);
  dist[local(c)] = 0;
  open.push({0.0, c});
  static const int dx[8] = {1, -1, 0, 0, 1, 1, -1, -1}, dy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  while (!open.empty()) {
    const auto [d, cell] = open.top();
    open.pop();
    if (d > dist[local(cell)]) continue;
    if (g.Traversable(cell)) {
      *out = cell;
      *len_m = d;
      return true;
    }
    for (int k = 0; k < 8; ++k) {
      const CellIndex n{cell.ix + dx[k], cell.iy + dy[k]};
      if (std::abs(n.ix - c.ix) > r || std::abs(n.iy - c.iy) > r) continue;
      if (!g.Inside(n) || g.Occupied(n) || !g.Explored(n)) continue;
      const double nd = d + (k < 4 ? 1.0 : M_SQRT2) * res;
      if (nd > escape_m || nd >= dist[local(n)]) continue;
      dist[local(n)] = nd;
      open.push({nd, n});
    }
  }
  return false;
}

// Every cell on the straight line between two cells is traversable.
bool Passable(const OccupancyGrid& g, const CellIndex& c, const PlanOptions& o);

bool LineOfSight(const OccupancyGrid& g, const Vec2& a, const Vec2& b, const PlanOptions& o) {
  const double len = (b - a).norm();
  const int steps = static_cast<int>(std::ceil(len / (0.25 * g.resolution_m()))) + 1;
  for (int i = 0; i <= steps; ++i)
    if (!Passable(g, g.ToCell(a + (b - a) * (static_cast<double>(i) / steps)), o)) return false;
  return true;
}

// A cell a path may cross.
bool Passable(const OccupancyGrid& g, const CellIndex& c, const PlanOptions& o) {
  if (g.Traversable(c)) return true;
  return o.unknown_is_free && g.Inside(c) && !g.Explored(c) && !g.Occupied(c) &&
         g.DistanceToObstacleM(c) > g.RequiredClearanceM();
}

struct QueueItem {
  double f;
  std::size_t idx;
  bool operator>(const QueueItem& o) const { return f > o.f; }
};
}  // namespace

bool StartCell(const OccupancyGrid& g, const Vec2& p, const PlanOptions& o, CellIndex* out,
               double* len_m) {
  if (SnapToTraversable(g, p, o.start_snap_m, out)) {
    *len_m = (g.ToWorld(*out) - p).norm();
    return true;
  }
  return EscapeToTraversable(g, p, o.escape_m, out, len_m);
}

const char* ToString(PlanStatus s) {
  switch (s) {
    case PlanStatus::kOk: return "ok";
    case PlanStatus::kStartBlocked: return "start_blocked";
    case PlanStatus::kGoalBlocked: return "goal_blocked";
    case PlanStatus::kNoPath: return "no_path";
  }
  return "?";
}

void PlanOptions::Validate() const {
  if (!(start_snap_m >= 0.0 && start_snap_m < 5.0))
    throw std::invalid_argument("plan.start_snap_m: must be in [0, 5)");
  if (!(escape_m >= 0.0 && escape_m <= 10.0))
    throw std::invalid_argument("plan.escape_m: must be in [0, 10] m");
  RequireOption(squeeze_m >= 0.0 && squeeze_m <= 1.0, "plan.squeeze_m", "must be in [0, 1] m");
  RequireOption(squeeze_cost >= 1.0 && squeeze_cost <= 1e4, "plan.squeeze_cost",
                "must be in [1, 10000]");
}

PlanResult PlanPath(const OccupancyGrid& g, const Vec2& start, const Vec2& goal,
                    const PlanOptions& options) {
  PlanResult res;
  CellIndex s, t;
  double escape_len_m = 0.0;
  if (!StartCell(g, start, options, &s, &escape_len_m)) {
    res.status = PlanStatus::kStartBlocked;
    return res;
  }
  (void)escape_len_m;  // the path itself starts at `start`: its length counts the escape
  t = g.ToCell(goal);
  if (!g.Traversable(t)) {
    res.status = PlanStatus::kGoalBlocked;
    return res;
  }
  const int w = g.width();
  const std::size_t cells = static_cast<std::size_t>(w) * g.height();
  std::vector<float> cost(cells, kInfF);
  std::vector<std::int32_t> parent(cells, -1);
  std::vector<char> closed(cells, 0);
  auto h = [&](const CellIndex& c) {  // octile distance, admissible on 8-connected grids
    const double dx = std::abs(c.ix - t.ix), dy = std::abs(c.iy - t.iy);
    return (std::max(dx, dy) + (M_SQRT2 - 1.0) * std::min(dx, dy));
  };
  std::priority_queue<QueueItem, std::vector<QueueItem>, std::greater<>> open;
  const std::size_t si = g.Index(s), ti = g.Index(t);
  cost[si] = 0;
  open.push({h(s), si});
  while (!open.empty()) {
    const std::size_t i = open.top().idx;
    open.pop();
    if (closed[i]) continue;
    closed[i] = 1;
    if (i == ti) break;
    const CellIndex c{static_cast<int>(i % w), static_cast<int>(i / w)};
    for (int d = 0; d < 8; ++d) {
      const CellIndex n{c.ix + kDx[d], c.iy + kDy[d]};
      if (!Passable(g, n, options)) continue;
      const std::size_t ni = g.Index(n);
      const double nc = cost[i] + kCost[d];
      if (nc < cost[ni]) {
        cost[ni] = static_cast<float>(nc);
        parent[ni] = static_cast<std::int32_t>(i);
        open.push({nc + h(n), ni});
      }
    }
  }
  if (!closed[ti]) {
    res.status = PlanStatus::kNoPath;
    return res;
  }
  std::vector<Vec2> cells_path;
  for (std::int64_t i = static_cast<std::int64_t>(ti); i >= 0; i = parent[i]) {
    cells_path.push_back(g.ToWorld({static_cast<int>(i % w), static_cast<int>(i / w)}));
    if (static_cast<std::size_t>(i) == si) break;
  }
  std::reverse(cells_path.begin(), cells_path.end());
  cells_path.front() = start;  // the robot starts where it is, not at a cell centre
  cells_path.back() = goal;
  // Shorten by line of sight (string pulling), so the length is not the staircase's.
  res.path_world.push_back(cells_path.front());
  std::size_t anchor = 0;
  while (anchor + 1 < cells_path.size()) {
    std::size_t far = anchor + 1;
    while (far + 1 < cells_path.size() && LineOfSight(g, cells_path[anchor], cells_path[far + 1], options))
      ++far;
    res.path_world.push_back(cells_path[far]);
    anchor = far;
  }
  for (std::size_t i = 1; i < res.path_world.size(); ++i)
    res.length_m += (res.path_world[i] - res.path_world[i - 1]).norm();
  res.status = PlanStatus::kOk;
  return res;
}

DistanceField::DistanceField(const OccupancyGrid& g, const Vec2& start, const PlanOptions& options)
    : grid_(&g), options_(options) {
  const std::size_t cells = static_cast<std::size_t>(g.width()) * g.height();
  dist_m_.assign(cells, kInfF);
  CellIndex s;
  double start_len_m = 0.0;
  if (!StartCell(g, start, options, &s, &start_len_m)) return;
  start_ok_ = true;
  squeeze_clearance_m_ =
      options.squeeze_m > 0.0 ? std::max(g.RequiredClearanceM() - options.squeeze_m, 1e-6) : 0.0;
  const std::size_t si = g.Index(s);
  start_idx_ = si;
  dist_m_[si] = static_cast<float>(start_len_m);
  open_.emplace_back(static_cast<double>(dist_m_[si]), si);
}

DistanceField::DistanceField(const OccupancyGrid& g, const Vec2& start, const PlanOptions& options,
                             const Eigen::AlignedBox2d& toward_world)
    : DistanceField(g, start, options) {
  if (!toward_world.isEmpty()) Retarget(toward_world);
}

void DistanceField::Retarget(const Eigen::AlignedBox2d& toward_world) {
  // The open cells keep their distances and take keys for the new box. An entry whose key
  // is above its cell's distance plus the old heuristic is a longer way pushed before a
  // shorter one: dropped, as the search would skip it (under the new keys it could not
  // be told from the cell's own entry). Both heuristics are consistent, so every cell
  // settled so far keeps its final distance.
  std::vector<std::pair<double, std::size_t>> open;
  open.reserve(open_.size());
  for (const auto& [key, idx] : open_)
    if (key <= dist_m_[idx] + Heuristic(idx)) open.emplace_back(key, idx);
  targeted_ = true;
  toward_ = toward_world;
  for (auto& [key, idx] : open) key = dist_m_[idx] + Heuristic(idx);
  std::make_heap(open.begin(), open.end(), std::greater<>());
  open_ = std::move(open);
}

double DistanceField::LowerBoundM(const Vec2& p) const {
  if (!start_ok_) return std::numeric_limits<double>::infinity();
  const int w = grid_->width();
  const Vec2 start = grid_->ToWorld(
      CellIndex{static_cast<int>(start_idx_ % w), static_cast<int>(start_idx_ / w)});
  // A path runs between cell centres, each step no shorter than the line it covers.
  const double line_m = (grid_->ToWorld(grid_->ToCell(p)) - start).norm();
  return std::max(0.0, dist_m_[start_idx_] + line_m - 1e-3);
}

double DistanceField::Heuristic(std::size_t idx) const {
  if (!targeted_ || toward_.isEmpty()) return 0.0;
  const int w = grid_->width();
  return toward_.exteriorDistance(
      grid_->ToWorld(CellIndex{static_cast<int>(idx % w), static_cast<int>(idx / w)}));
}

bool DistanceField::Final(std::size_t idx) const {
  // Every open cell n has a key of at least open_.front(): a way to idx through n is at
  // least dist(n) + |n - idx| >= key(n) - Heuristic(idx) (the heuristic grows by no more
  // than the straight-line distance), so once the least key less idx's heuristic is no
  // less than idx's tentative distance, no shorter way to it is left to find.
  return open_.empty() || open_.front().first - Heuristic(idx) >= dist_m_[idx];
}

bool DistanceField::Enterable(const CellIndex& n) const {
  const OccupancyGrid& g = *grid_;
  return Passable(g, n, options_) ||
         (squeeze_clearance_m_ > 0.0 && g.Inside(n) && g.Explored(n) && !g.Occupied(n) &&
          g.DistanceToObstacleM(n) >= squeeze_clearance_m_);
}

void DistanceField::Settle(std::size_t idx, double limit_m) const {
  const OccupancyGrid& g = *grid_;
  const int w = g.width();
  const double res = g.resolution_m();
  const std::greater<> later;
  // Every cell still open is at least open_.front() away (for a targeted field, its key
  // bounds the way through it, see Final). The steps cost their length, so the
  // heuristic is consistent and a cell's distance is final once it is taken off the heap.
  while (!Final(idx) && open_.front().first <= limit_m) {
    std::pop_heap(open_.begin(), open_.end(), later);
    const auto [key, at] = open_.back();
    open_.pop_back();
    const double f = dist_m_[at];  // its distance
    if (key > f + Heuristic(at)) continue;  // a longer way to it, pushed before
    ++settled_;
    const CellIndex c{static_cast<int>(at % w), static_cast<int>(at / w)};
    for (int d = 0; d < 8; ++d) {
      const CellIndex n{c.ix + kDx[d], c.iy + kDy[d]};
      double step = kCost[d] * res;
      if (!Passable(g, n, options_)) {
        if (!Enterable(n)) continue;
        step *= options_.squeeze_cost;  // a squeeze
      }
      const std::size_t ni = g.Index(n);
      const float nd = static_cast<float>(f + step);
      if (nd < dist_m_[ni]) {
        dist_m_[ni] = nd;
        open_.emplace_back(static_cast<double>(nd) + Heuristic(ni), ni);
        std::push_heap(open_.begin(), open_.end(), later);
      }
    }
  }
}

bool DistanceField::InPocket(std::size_t idx) const {
  const OccupancyGrid& g = *grid_;
  if (probe_.empty()) probe_.assign(dist_m_.size(), kUnprobed);
  if (probe_[idx] != kUnprobed) return probe_[idx] == kPocket;
  if (std::isfinite(dist_m_[idx])) return false;  // reached already
  const int w = g.width();
  // A flood fill over the cells a path may enter. It stops at a cell the search has
  // reached (the start among them) or one an earlier flood found not to be in a pocket,
  // and after kMaxPocketCells cells: then idx is not in one. Every cell it visited shares
  // idx's answer, so no cell is flooded twice for a field.
  std::vector<std::size_t> seen{idx}, todo{idx};
  probe_[idx] = kFlooding;
  bool pocket = true;
  while (!todo.empty() && pocket) {
    const std::size_t at = todo.back();
    todo.pop_back();
    const CellIndex c{static_cast<int>(at % w), static_cast<int>(at / w)};
    for (int d = 0; d < 8 && pocket; ++d) {
      const CellIndex n{c.ix + kDx[d], c.iy + kDy[d]};
      if (!Enterable(n)) continue;
      const std::size_t ni = g.Index(n);
      if (probe_[ni] == kFlooding) continue;
      if (probe_[ni] == kNotPocket || std::isfinite(dist_m_[ni]) || seen.size() >= kMaxPocketCells) {
        pocket = false;
        break;
      }
      probe_[ni] = kFlooding;
      seen.push_back(ni);
      todo.push_back(ni);
    }
  }
  for (std::size_t i : seen) probe_[i] = pocket ? kPocket : kNotPocket;
  if (pocket) pocket_cells_ += seen.size();
  return pocket;
}

void DistanceField::SettleOrProbe(std::size_t idx, double limit_m) const {
  Settle(idx, std::min(limit_m, kPocketProbeM));
  if (limit_m <= kPocketProbeM || Final(idx)) return;
  if (InPocket(idx)) return;
  Settle(idx, limit_m);
}

double DistanceField::DistanceM(const Vec2& p) const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const CellIndex c = grid_->ToCell(p);
  if (!grid_->Inside(c) || !start_ok_) return kInf;
  const std::size_t idx = grid_->Index(c);
  // No path steps onto a cell it may not enter (only the start may be one).
  if (idx != start_idx_ && !Enterable(c)) return Unreachable();
  if (!probe_.empty() && probe_[idx] == kPocket) return Unreachable();
  SettleOrProbe(idx, kInf);
  if (!probe_.empty() && probe_[idx] == kPocket) return Unreachable();
  if (std::isinf(dist_m_[idx])) answered_unreachable_ = true;
  return dist_m_[idx];
}

double DistanceField::Unreachable() const {
  answered_unreachable_ = true;
  return std::numeric_limits<double>::infinity();
}

double DistanceField::DistanceWithinM(const Vec2& p, double within_m, bool* exact) const {
  // (A bounded query settles at most within_m: it needs no pocket probe, and answers
  // cells it cannot reach with the bound, as an unbounded search cut at within_m would.)
  *exact = true;
  const CellIndex c = grid_->ToCell(p);
  if (!grid_->Inside(c)) return std::numeric_limits<double>::infinity();
  // Once DistanceM has answered a cell unreachable, a search without the shortcuts would
  // have settled every reachable cell: every answer is exact from then on, as it was.
  if (answered_unreachable_ || targeted_) return DistanceM(p);
  const std::size_t idx = grid_->Index(c);
  Settle(idx, within_m);
  if (Final(idx)) return dist_m_[idx];
  // Every open cell is at least open_.front() from the start, and so is p.
  *exact = false;
  return open_.front().first;
}

}  // namespace roomex

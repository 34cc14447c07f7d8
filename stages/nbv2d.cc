#include "stages/nbv2d.h"

#include "stages/places.h"
#include "stages/types.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>

namespace roomex {
namespace {
// Every cell on the way from `a` to `b` is explored and not occupied.
bool SeesThrough(const OccupancyGrid& g, const Vec2& a, const Vec2& b) {
  const int steps = static_cast<int>(std::ceil((b - a).norm() / (0.5 * g.resolution_m()))) + 1;
  for (int i = 0; i <= steps; ++i) {
    const CellIndex c = g.ToCell(a + (b - a) * (static_cast<double>(i) / steps));
    if (!g.Explored(c) || g.Occupied(c)) return false;
  }
  return true;
}
}  // namespace

const char* ToString(Candidate::Status s) {
  switch (s) {
    case Candidate::Status::kOk: return "ok";
    case Candidate::Status::kBlocked: return "blocked";
    case Candidate::Status::kUnreachable: return "unreachable";
    case Candidate::Status::kVisited: return "visited";
    case Candidate::Status::kClosed: return "closed";
    case Candidate::Status::kNoGain: return "no_gain";
  }
  return "?";
}

void Nbv2dOptions::Validate() const {
  RequireOption(candidate_distance_m > 0.0, "nbv2d.candidate_distance_m", "must be > 0");
  RequireOption(search_step_m > 0.0, "nbv2d.search_step_m", "must be > 0");
  RequireOption(search_max_m >= 0.0, "nbv2d.search_max_m", "must be >= 0");
  RequireOption(k1 >= 0.0, "nbv2d.k1", "must be >= 0 (0 = sensor max range)");
  RequireOption(k2 >= 0.0, "nbv2d.k2", "must be >= 0 (0 = 1/N)");
  RequireOption(visited_radius_m >= 0.0, "nbv2d.visited_radius_m", "must be >= 0");
  RequireOption(min_path_m > 0.0, "nbv2d.min_path_m", "must be > 0");
  RequireOption(closed_probe_m > 0.0, "nbv2d.closed_probe_m", "must be > 0");
  RequireOption(unreachable_retries >= 0 && unreachable_retries <= 100, "nbv2d.unreachable_retries",
                "must be in [0, 100]");
  RequireOption(fallback_radius_m >= 0.0 && fallback_radius_m <= 100.0, "nbv2d.fallback_radius_m",
                "must be in [0, 100] m");
  RequireOption(search_max_m <= 100.0, "nbv2d.search_max_m", "must be at most 100 m");
  RequireOption(peek_gain_m >= 0.0 && peek_gain_m <= 100.0, "nbv2d.peek_gain_m",
                "must be in [0, 100] m");
  RequireOption(unbacked_edge_m == 0.0 || (unbacked_edge_m >= 0.1 && unbacked_edge_m <= 100.0),
                "nbv2d.unbacked_edge_m", "must be 0 (off) or in [0.1, 100] m");
  RequireOption(search_step_m >= 0.001, "nbv2d.search_step_m", "must be at least 0.001 m");
  RequireOption(search_max_m / search_step_m <= 10000.0, "nbv2d.search_step_m",
                "with nbv2d.search_max_m gives more than 10000 search steps per candidate");
  RequireOption(min_gain_m2 >= 0.0 && min_gain_m2 <= 1000.0, "nbv2d.min_gain_m2",
                "must be in [0, 1000] m^2");
  RequireOption(min_open_fraction >= 0.0 && min_open_fraction <= 1.0, "nbv2d.min_open_fraction",
          "must be in [0, 1]");
}

double OpenFraction(const JumpEdge& je, const OccupancyGrid& grid, double probe_m) {
  const Segment2& e = je.seg;
  const Vec2 d = (e.b - e.a) / std::max(e.length(), 1e-12);
  const Vec2 outward(d.y(), -d.x());  // the explored side is on the left
  const int samples = std::max(4, static_cast<int>(std::ceil(e.length() / grid.resolution_m())));
  int open = 0;
  for (int i = 0; i < samples; ++i) {
    const Vec2 p = e.a + ((i + 0.5) / samples) * (e.b - e.a) + probe_m * outward;
    const CellIndex c = grid.ToCell(p);
    open += !grid.Explored(c) && !grid.Occupied(c);
  }
  return static_cast<double>(open) / samples;
}

double VisibleUnknownM2(const OccupancyGrid& grid, const Vec2& p_world, double range_m,
                        double stop_at_m2) {
  const double res = grid.resolution_m();
  if (!(range_m > 0.0) || !std::isfinite(range_m)) return 0.0;
  const int rays = static_cast<int>(
      std::clamp(std::ceil(2.0 * M_PI * range_m / (4.0 * res)), 360.0, 3600.0));
  const int steps = static_cast<int>(std::min(std::ceil(range_m / res), 100000.0));
  const double step = range_m / steps, dtheta = 2.0 * M_PI / rays;
  double area_m2 = 0.0;
  for (int k = 0; k < rays; ++k) {
    const Vec2 u(std::cos(k * dtheta), std::sin(k * dtheta));
    for (int i = 1; i <= steps; ++i) {
      const double r = i * step;
      const CellIndex c = grid.ToCell(p_world + r * u);
      if (!grid.Inside(c)) {  // beyond the grid nothing is explored: the ray's sector
        area_m2 += 0.5 * dtheta * (range_m * range_m - (r - step) * (r - step));
        break;
      }
      if (grid.Wall(c)) break;
      // The ray's sector, one step, where the cell is neither explored nor an obstacle.
      if (!grid.Explored(c) && !grid.Occupied(c)) area_m2 += r * dtheta * step;
    }
    if (stop_at_m2 > 0.0 && area_m2 >= stop_at_m2) break;
  }
  return area_m2;
}

double SubtendedAngleRad(const Vec2& c, const Segment2& e) {
  const Vec2 u = e.a - c, v = e.b - c;
  const double nu = u.norm(), nv = v.norm();
  if (nu < 1e-12 || nv < 1e-12) return 0.0;
  return std::acos(std::clamp(u.dot(v) / (nu * nv), -1.0, 1.0));
}

Nbv2d::Nbv2d(const Nbv2dOptions& options, double sensor_max_range_m)
    : options_(options), sensor_max_range_m_(sensor_max_range_m) {
  options_.Validate();
}

struct Nbv2d::Context {
  const std::vector<JumpEdge>& jump_edges;
  const OccupancyGrid& grid;
  const DistanceField& distances;
  const std::vector<Vec2>& visited_xy;
  const std::vector<Vec2>& blocked_xy;
  NearPlaces visited;
  NearPlaces failed;
  NearPlaces blocked;
  std::vector<char> open;
  double k1 = 0.0, k2 = 0.0;
};

const std::vector<Nbv2d::WindowCell>& Nbv2d::WindowCells(double resolution_m) const {
  if (window_resolution_m_ == resolution_m) return window_;
  const int r = static_cast<int>(std::ceil(options_.fallback_radius_m / resolution_m));
  window_.clear();
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      window_.push_back({dx, dy, static_cast<int>(window_.size()), std::hypot(dx, dy)});
  // By distance from the centre cell; among equals, in row order (stable).
  std::stable_sort(window_.begin(), window_.end(),
                   [](const WindowCell& a, const WindowCell& b) { return a.d_cells < b.d_cells; });
  window_resolution_m_ = resolution_m;
  return window_;
}

Candidate Nbv2d::Place(const Context& ctx, int j, bool exact_only) const {
  const OccupancyGrid& grid = ctx.grid;
  const Segment2& e = ctx.jump_edges[j].seg;
  const Vec2 d = (e.b - e.a) / std::max(e.length(), 1e-12);
  const Vec2 inward(-d.y(), d.x());  // the explored side is on the left
  Candidate c;
  c.jump_edge = j;
  c.status = Candidate::Status::kBlocked;
  c.position_world = e.mid() + options_.candidate_distance_m * inward;
  if (!ctx.open[j]) {
    c.status = Candidate::Status::kClosed;
    return c;
  }
  // Path length to p: exact within exact_path_m (or always, with exact_only), else a
  // lower bound (a far spot is taken on trust until its candidate would win).
  auto path_to = [&](const Vec2& p, bool* exact) {
    if (exact_only || options_.exact_path_m <= 0.0) {
      *exact = true;
      return ctx.distances.DistanceM(p);
    }
    return ctx.distances.DistanceWithinM(p, options_.exact_path_m, exact);
  };
  // The spot l in front of the midpoint, or the nearest traversable and reachable one
  // farther in or along the edge; failing those, the reachable cell nearest to the
  // first spot that is not spent and sees the edge's midpoint; failing that too, the
  // reachable spot nearest to the edge, if nearer than every past scan by peek_gain_m.
  // A spot near a goal the robot could not reach is passed over in each search, so that
  // an edge whose first spot turned out blocked (furniture seen late) gets another; once
  // more than unreachable_retries such goals lie near the edge (as far as any search
  // below may place its spot), a spot near one is taken again.
  static constexpr double kAlong[] = {0.5, 0.35, 0.65, 0.2, 0.8};
  const double reach_m = options_.candidate_distance_m +
                         std::max(options_.search_max_m, options_.fallback_radius_m) +
                         options_.visited_radius_m;
  int blocked_here = 0;
  for (const Vec2& f : ctx.blocked_xy) blocked_here += PointSegmentDistance(f, e) <= reach_m;
  const bool look_on = blocked_here <= options_.unreachable_retries;
  bool any_traversable = false;
  for (double dist = options_.candidate_distance_m;
       dist <= options_.candidate_distance_m + options_.search_max_m + 1e-9 &&
       c.status != Candidate::Status::kOk;
       dist += options_.search_step_m) {
    for (double t : kAlong) {
      const Vec2 p = e.a + t * (e.b - e.a) + dist * inward;
      if (!grid.Traversable(grid.ToCell(p))) continue;
      any_traversable = true;
      if (look_on && ctx.blocked.Near(p)) continue;  // the robot could not get there
      bool exact = true;
      const double path = path_to(p, &exact);
      if (!std::isfinite(path)) continue;
      c.position_world = p;
      c.path_m = path;
      c.path_exact = exact;
      c.status = Candidate::Status::kOk;
      break;
    }
  }
  if (c.status != Candidate::Status::kOk) {
    const Vec2 spot = c.position_world;
    // The doorway stand-in (peek_gain_m) takes, from the same window, the spots nearer to
    // the edge than every past scan by the gain.
    double peek_within_m = -1.0;
    if (options_.peek_gain_m > 0.0) {
      double nearest_scan_m = std::numeric_limits<double>::infinity();
      for (const Vec2& v : ctx.visited_xy)
        nearest_scan_m = std::min(nearest_scan_m, PointSegmentDistance(v, e));
      peek_within_m = nearest_scan_m - options_.peek_gain_m;
    }
    // (to_edge, the cell's place in row order, the spot): the doorway stand-ins.
    std::vector<std::tuple<double, int, Vec2>> peeks;
    const CellIndex s = grid.ToCell(spot);
    // The cell nearest to the spot that passes (ties in row order). The window's cells
    // come nearest to the spot's cell first, so the search ends once no cell left can be
    // nearer than the best (the spot lies within half a diagonal of its cell's centre);
    // it covers the whole window only when no cell passes.
    const double res = grid.resolution_m();
    double best = std::numeric_limits<double>::infinity();
    int best_order = 0;
    for (const WindowCell& w : WindowCells(res)) {
      if ((w.d_cells - M_SQRT1_2) * res > best + 1e-9) break;  // (slack: a corner tie)
      const CellIndex n{s.ix + w.dx, s.iy + w.dy};
      if (!grid.Traversable(n)) continue;
      const Vec2 p = grid.ToWorld(n);
      const double dd = (p - spot).norm();
      if (dd > options_.fallback_radius_m) continue;
      if (peek_within_m > 0.0) {
        const double to_edge = PointSegmentDistance(p, e);
        if (to_edge < peek_within_m) peeks.emplace_back(to_edge, w.row_order, p);
      }
      if (dd > best || (dd == best && w.row_order > best_order)) continue;
      if (ctx.visited.Near(p) || (look_on && ctx.blocked.Near(p))) continue;
      if (!SeesThrough(grid, p, e.mid() + 0.05 * inward)) continue;
      bool exact = true;
      const double path = path_to(p, &exact);
      if (!std::isfinite(path)) continue;
      best = dd;
      best_order = w.row_order;
      c.position_world = p;
      c.path_m = path;
      c.path_exact = exact;
      c.status = Candidate::Status::kOk;
    }
    if (c.status != Candidate::Status::kOk) {
      // Nearest to the edge first (ties in row order, which is deterministic); paths are
      // asked for in that order only.
      std::sort(peeks.begin(), peeks.end(), [](const auto& a, const auto& b) {
        return std::get<0>(a) < std::get<0>(b) ||
               (std::get<0>(a) == std::get<0>(b) && std::get<1>(a) < std::get<1>(b));
      });
      for (const auto& [to_edge, order, p] : peeks) {
        if (ctx.visited.Near(p) || ctx.failed.Near(p)) continue;
        bool exact = true;
        const double path = path_to(p, &exact);
        if (!std::isfinite(path)) continue;
        c.position_world = p;
        c.path_m = path;
        c.path_exact = exact;
        c.status = Candidate::Status::kOk;
        break;
      }
    }
    if (c.status != Candidate::Status::kOk)
      c.status = any_traversable ? Candidate::Status::kUnreachable : Candidate::Status::kBlocked;
  }
  if (c.status == Candidate::Status::kOk) {
    if (ctx.failed.Near(c.position_world))
      c.status = Candidate::Status::kUnreachable;
    else if (ctx.visited.Near(c.position_world))
      c.status = Candidate::Status::kVisited;
  }
  if (c.status != Candidate::Status::kOk) {
    c.path_m = 0.0;
    c.path_exact = true;
    return c;
  }
  double sum_alpha = 0.0;
  for (std::size_t i = 0; i < ctx.jump_edges.size(); ++i)
    if (ctx.open[i]) sum_alpha += SubtendedAngleRad(c.position_world, ctx.jump_edges[i].seg);
  c.distance_term = ctx.k1 / std::max(c.path_m, options_.min_path_m);
  c.angle_term = ctx.k2 * sum_alpha;
  c.score = c.distance_term + c.angle_term;
  return c;
}

std::vector<JumpEdge> UnbackedRealEdges(const std::vector<std::pair<Segment2, EdgeKind>>& boundary,
                                        const OccupancyGrid& grid, double min_length_m,
                                        double max_turn_rad, std::size_t max_samples,
                                        int* skipped) {
  if (skipped) *skipped = 0;
  const double step = grid.resolution_m();
  auto backed = [&](const Vec2& p) {
    const CellIndex c = grid.ToCell(p);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (grid.Occupied({c.ix + dx, c.iy + dy})) return true;
    return false;
  };
  // Runs of unbacked samples, edge by edge, whatever their length: a door seen at a slant
  // may end up as a bulge of short real edges, none a door wide on its own.
  std::vector<Segment2> runs;
  std::size_t samples = 0;
  for (const auto& [e, kind] : boundary) {
    if (kind != EdgeKind::kReal || e.length() <= 0.0) continue;
    const int n = std::max(1, static_cast<int>(std::ceil(e.length() / step)));
    if (samples + static_cast<std::size_t>(n) > max_samples) {
      if (skipped) ++*skipped;
      continue;
    }
    samples += static_cast<std::size_t>(n);
    // Sample i stands for [i, i + 1) / n of the edge; a run [first, i) of unbacked ones.
    // A run to an end of the edge ends exactly at its vertex, so that it chains on.
    auto at = [&](int i) { return i == 0 ? e.a : i == n ? e.b : Vec2(e.a + (static_cast<double>(i) / n) * (e.b - e.a)); };
    int first = -1;
    for (int i = 0; i <= n; ++i) {
      const bool open = i < n && !backed(e.a + ((i + 0.5) / n) * (e.b - e.a));
      if (open && first < 0) first = i;
      if (open || first < 0) continue;
      runs.push_back({at(first), at(i)});
      first = -1;
    }
  }
  std::vector<JumpEdge> out;
  for (const Segment2& r : LongPiecesAndChainedShortOnes(runs, max_turn_rad, min_length_m))
    out.push_back({r});
  return out;
}

Nbv2dResult Nbv2d::Run(const std::vector<JumpEdge>& jump_edges, const OccupancyGrid& grid,
                       const DistanceField& distances, const std::vector<Vec2>& visited,
                       const std::vector<Vec2>& failed, const std::vector<Vec2>& blocked,
                       const std::vector<Vec2>& no_gain) const {
  Nbv2dResult out;
  const int n = static_cast<int>(jump_edges.size());
  Context ctx{jump_edges,
              grid,
              distances,
              visited,
              blocked,
              NearPlaces(visited, options_.visited_radius_m),
              NearPlaces(failed, options_.visited_radius_m),
              NearPlaces(blocked, options_.visited_radius_m),
              std::vector<char>(n),
              0.0,
              0.0};
  // Closed jump edges are no frontier: they get no candidate and do not count in N.
  int num_open = 0;
  for (int j = 0; j < n; ++j) {
    ctx.open[j] = OpenFraction(jump_edges[j], grid, options_.closed_probe_m) >= options_.min_open_fraction;
    num_open += ctx.open[j];
  }
  out.k1 = ctx.k1 = options_.k1 > 0 ? options_.k1 : sensor_max_range_m_;
  out.k2 = ctx.k2 = options_.k2 > 0 ? options_.k2 : (num_open > 0 ? 1.0 / num_open : 0.0);
  for (int j = 0; j < n; ++j) out.candidates.push_back(Place(ctx, j, /*exact_only=*/false));
  auto best_of = [&out]() {
    int best = -1;
    for (int i = 0; i < static_cast<int>(out.candidates.size()); ++i)
      if (out.candidates[i].status == Candidate::Status::kOk &&
          (best < 0 || out.candidates[i].score > out.candidates[best].score))
        best = i;
    return best;
  };
  // The leader must see enough unexplored area (min_gain_m2), or it is passed over; and a
  // far candidate scored with a lower bound of its path has an upper bound of its score:
  // while one of them leads, its path is made exact and it is scored again. The rays come
  // first (a far path costs more). Each round passes one candidate over or makes one
  // exact (one that exact placement moved is looked at again): at most 3n rounds.
  const NearPlaces seen_no_gain(no_gain, options_.visited_radius_m);
  out.best = best_of();
  while (out.best >= 0) {
    Candidate& c = out.candidates[out.best];
    if (options_.min_gain_m2 > 0.0 && c.visible_unknown_m2 < 0.0) {
      if (seen_no_gain.Near(c.position_world)) {
        c.status = Candidate::Status::kNoGain;
      } else {
        c.visible_unknown_m2 =
            VisibleUnknownM2(grid, c.position_world, sensor_max_range_m_, options_.min_gain_m2);
        if (c.visible_unknown_m2 < options_.min_gain_m2) c.status = Candidate::Status::kNoGain;
      }
    } else if (!c.path_exact) {
      const Candidate exact = Place(ctx, c.jump_edge, /*exact_only=*/true);
      const bool same_spot = (exact.position_world - c.position_world).norm() < 1e-9;
      const double seen_m2 = c.visible_unknown_m2;
      c = exact;
      if (same_spot) c.visible_unknown_m2 = seen_m2;
    } else {
      break;
    }
    out.best = best_of();
  }
  return out;
}

}  // namespace roomex

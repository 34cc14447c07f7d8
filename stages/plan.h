// Plan: shortest paths on an occupancy grid's traversable cells (8-connected).
// A* for one goal; a Dijkstra distance field for the path lengths d_j to many goals.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "stages/grid.h"

namespace roomex {

enum class PlanStatus { kOk, kStartBlocked, kGoalBlocked, kNoPath };
const char* ToString(PlanStatus s);

struct PlanResult {
  PlanStatus status = PlanStatus::kNoPath;
  std::vector<Vec2> path_world;  // start ... goal, shortened by line of sight
  double length_m = 0.0;         // length of path_world
};

// The start cell may be non-traversable (a robot grazing an inflated obstacle): the
// search then starts from the nearest traversable cell within `start_snap_m`.
struct PlanOptions {
  double start_snap_m = 0.3;
  // When no traversable cell lies within start_snap_m (the robot stands where obstacles
  // seen since make its spot look too narrow, e.g. among chairs), the search starts from
  // the nearest traversable cell reachable over cells that are merely not occupied,
  // within this path length. The robot got there, so it can get out; without this the
  // whole map looks unreachable and the exploration ends early.
  double escape_m = 1.5;
  // Optimistic planning: paths may cross cells not yet explored (unless near an
  // observed obstacle), as frontier planners do; the goal itself must be traversable.
  // Off by default: on the IPA maps it sent the robot into pockets it then could not
  // plan out of, and lowered room recall on the furnished maps (see the closing notes).
  bool unknown_is_free = false;
  // Squeezes, for the distance field of the explorer's own map (not PlanPath): obstacle
  // cells from scans lie up to half a cell (plus range noise) off the true surface, so a
  // passage the robot drove through can look a cell or two too narrow once more scans
  // are in. Explored, unoccupied cells with at least the robot's clearance less this may
  // be crossed, at squeeze_cost times their length: a way through is found where there
  // is no other, and never preferred to one. If the robot cannot pass after all, it says
  // so and the goal is given up. 0 = off.
  double squeeze_m = 0.1;
  double squeeze_cost = 10.0;
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("start_snap_m", start_snap_m);
    v("escape_m", escape_m);
    v("unknown_is_free", unknown_is_free);
    v("squeeze_m", squeeze_m);
    v("squeeze_cost", squeeze_cost);
  }
  void Validate() const;
};

// The cell a search from `p` starts at: the nearest traversable one within start_snap_m,
// or else the escape (escape_m); `*len_m` is the way there. False if neither exists.
bool StartCell(const OccupancyGrid& grid, const Vec2& p, const PlanOptions& options,
               CellIndex* out, double* len_m);

PlanResult PlanPath(const OccupancyGrid& grid, const Vec2& start, const Vec2& goal,
                    const PlanOptions& options = {});

// Path lengths from `start` to every traversable cell (infinity where unreachable);
// squeezes (PlanOptions::squeeze_m) count squeeze_cost times their length. Dijkstra's
// search runs only as far as the queries need: a query settles cells in order of their
// distance until its own is final, so that a decision looking near the robot (a 3D view
// in its room) does not pay for the whole building. The grid must outlive the field and
// not change while it is used.
//
// DistanceM never settles the whole map to learn that its cell cannot be reached: a cell
// no path may enter is unreachable at once, and before it would settle cells beyond
// kPocketProbeM, a flood fill from its cell bounded by kMaxPocketCells tells whether it
// lies in a pocket (a part of the map cut off from the start, such as the floor behind
// furniture); what the fill found is remembered per cell, so that every later query in
// the same part is answered at once. Only a cell in a cut-off part larger than that costs
// a search of the whole reachable map, and then once per field.
class DistanceField {
 public:
  DistanceField(const OccupancyGrid& grid, const Vec2& start, const PlanOptions& options = {});
  // A field that settles towards `toward_world` first: cells in A*'s order, with the
  // straight-line distance to the box as the heuristic. Every answer is as exact as the
  // plain field's, but a query for a cell in the box settles about the ellipse between the
  // start and the box rather than the whole disc out to it: the cost of the way to one
  // far room, not of everything as far. (DistanceWithinM answers as DistanceM does: the
  // order gives no bound on the cells left open.)
  DistanceField(const OccupancyGrid& grid, const Vec2& start, const PlanOptions& options,
                const Eigen::AlignedBox2d& toward_world);
  double DistanceM(const Vec2& p_world) const;  // infinity if unreachable
  // The same, settling cells no farther than `within_m` from the start: exact (and
  // *exact true) when p's distance is at most within_m or the search has run out of
  // cells (infinity); otherwise a lower bound on it, more than within_m (*exact false),
  // also for a cell it could not reach (no pocket probe: the cost is bounded already).
  // After DistanceM has answered some cell unreachable, every answer is exact (a search
  // to that answer without the shortcuts would have settled every reachable cell).
  double DistanceWithinM(const Vec2& p_world, double within_m, bool* exact) const;
  // A lower bound on DistanceM(p) that needs no search (the straight line from the start
  // cell, less a millimetre for rounding); infinity when the start is not ok.
  double LowerBoundM(const Vec2& p_world) const;
  bool start_ok() const { return start_ok_; }
  // Settles towards `toward_world` from now on (an empty box: in the plain order, but the
  // field stays one whose DistanceWithinM answers as DistanceM). What is settled stays:
  // the fields towards several boxes in turn share their work.
  void Retarget(const Eigen::AlignedBox2d& toward_world);
  // The search has run out of cells: every reachable cell is settled, and any query is
  // answered at once.
  bool exhausted() const { return open_.empty(); }
  std::size_t cells_settled() const { return settled_; }
  // Cells found in pockets (cut off, known unreachable without a full search).
  std::size_t pocket_cells() const { return pocket_cells_; }

  static constexpr double kPocketProbeM = 10.0;
  static constexpr std::size_t kMaxPocketCells = 20000;

 private:
  // Whether a path may step onto cell n (traversable, or a squeeze).
  bool Enterable(const CellIndex& n) const;
  // Whether cell idx lies in a part of the map cut off from the start of at most
  // kMaxPocketCells cells (remembered in probe_); false when it is reached, reachable or
  // too large to tell.
  bool InPocket(std::size_t idx) const;
  // Settles up to limit_m, first proving idx cut off if that would run past kPocketProbeM.
  void SettleOrProbe(std::size_t idx, double limit_m) const;
  // Settles cells until cell idx is final or the nearest open cell is beyond limit_m.
  void Settle(std::size_t idx, double limit_m) const;
  // The search's heuristic at cell idx: the distance from its centre to toward_ (0 for a
  // plain field). A lower bound on the way from it to any cell in the box.
  double Heuristic(std::size_t idx) const;
  // Whether no open cell can lead to a shorter way to idx than the one found.
  bool Final(std::size_t idx) const;
  // Infinity, noting that DistanceM has answered a cell inside the grid unreachable.
  double Unreachable() const;
  const OccupancyGrid* grid_;
  PlanOptions options_;
  double squeeze_clearance_m_ = 0.0;
  mutable std::vector<float> dist_m_;
  mutable std::vector<std::pair<double, std::size_t>> open_;  // a min-heap of (distance, cell)
  mutable std::size_t settled_ = 0;
  // Per cell, what a pocket probe found (allocated at the first probe).
  enum : std::uint8_t { kUnprobed = 0, kFlooding, kNotPocket, kPocket };
  mutable std::vector<std::uint8_t> probe_;
  mutable std::size_t pocket_cells_ = 0;
  // DistanceM answered a cell inside the grid unreachable: before the shortcuts that
  // settled the whole map, so later bounded queries answer exactly (DistanceWithinM).
  mutable bool answered_unreachable_ = false;
  std::size_t start_idx_ = 0;
  bool start_ok_ = false;
  bool targeted_ = false;         // keys are distance + Heuristic, not the distance alone
  Eigen::AlignedBox2d toward_;    // the box a targeted field settles towards
};

}  // namespace roomex

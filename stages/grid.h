// Grid: the occupancy grid of the explored map (paper section 2, lowest level), for
// path planning. A cell is explored once it lies inside a measurement polygon, occupied
// once a point of the obstacle band falls in it. Grows as the map grows.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "stages/types.h"

namespace roomex {

struct GridOptions {
  double resolution_m = 0.05;   // cell edge
  double robot_radius_m = 0.3;  // obstacles are inflated by this for planning
  double margin_m = 2.0;        // extra space added whenever the grid grows
  // Obstacle cells are up to half a cell (plus range noise) off the true surface, so a
  // passage the robot just drove through can look too narrow by a cell: traversable
  // cells need a clearance above robot_radius_m minus this.
  double clearance_tolerance_m = 0.0;
  // Clearances are kept up to this distance (farther is stored as this), so that a scan
  // recomputes them only within this distance of the cells it changed, whatever the size
  // of the building. Must exceed robot_radius_m.
  double clearance_cap_m = 2.0;
  // The most cells the grid may hold (about 20 bytes each with the planner's layers):
  // 25 M cells at 0.05 m is 62,500 m^2, e.g. 250 x 250 m. Growing past it is refused.
  double max_cells = 25e6;
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("resolution_m", resolution_m);
    v("robot_radius_m", robot_radius_m);
    v("margin_m", margin_m);
    v("clearance_tolerance_m", clearance_tolerance_m);
    v("clearance_cap_m", clearance_cap_m);
    v("max_cells", max_cells);
  }
  void Validate() const;
};

struct CellIndex {
  int ix = 0;
  int iy = 0;
  bool operator==(const CellIndex& o) const { return ix == o.ix && iy == o.iy; }
};

class OccupancyGrid {
 public:
  // kWall: a return of the high room band fell in it (a wall, not furniture), for the
  // room segmentation (stages/grid_rooms.h); planning ignores it.
  enum Flag : std::uint8_t { kExplored = 1, kOccupied = 2, kWall = 4 };
  explicit OccupancyGrid(const GridOptions& options);

  // Marks the inside of `ring` explored (even-odd over the given rings).
  void MarkExplored(const std::vector<Ring2>& rings);
  void MarkOccupied(const std::vector<Vec2>& points_world);
  // Marks the cells of high-band returns kWall; points outside the grid are skipped.
  void MarkWalls(const std::vector<Vec2>& points_world);
  // Sets a rectangle of cells directly (simulation ground truth, tests).
  void Resize(const Vec2& min_world, const Vec2& max_world);
  void SetFlag(const CellIndex& c, std::uint8_t flag);

  // Brings the clearance and the traversable mask up to date: traversable is explored
  // (or any cell, if require_explored is false), and farther than RequiredClearanceM()
  // from every occupied cell. Only the cells within clearance_cap_m of what changed since
  // the last call are recomputed (the first call, or a change of require_explored,
  // recomputes all); the result equals a recomputation of the whole grid.
  void UpdateTraversable(bool require_explored = true);
  // The per-cell queries are defined here, inline: the planners call them millions of
  // times a scan.
  bool Inside(const CellIndex& c) const {
    return c.ix >= 0 && c.iy >= 0 && c.ix < width_ && c.iy < height_;
  }
  bool Traversable(const CellIndex& c) const {
    return Inside(c) && !traversable_.empty() && traversable_[Index(c)];
  }
  bool Occupied(const CellIndex& c) const { return Inside(c) && (flags_[Index(c)] & kOccupied); }
  bool Explored(const CellIndex& c) const { return Inside(c) && (flags_[Index(c)] & kExplored); }
  bool Wall(const CellIndex& c) const { return Inside(c) && (flags_[Index(c)] & kWall); }
  // All flags of a cell at once (0 outside the grid), for loops over many cells.
  std::uint8_t Flags(const CellIndex& c) const {
    return c.ix >= 0 && c.iy >= 0 && c.ix < width_ && c.iy < height_ ? flags_[Index(c)] : 0;
  }
  // Distance to the nearest occupied cell, at most clearance_cap_m (after
  // UpdateTraversable).
  double DistanceToObstacleM(const CellIndex& c) const {
    if (!Inside(c) || clearance_m_.empty()) return 0.0;
    return clearance_m_[Index(c)];
  }
  // Clearance a traversable cell needs: the robot radius less the tolerance.
  double RequiredClearanceM() const;

  // Cells the grid would hold after growing to contain [min_world, max_world] (with its
  // margin); growing beyond options().max_cells throws std::length_error naming it.
  double CellsToContain(const Vec2& min_world, const Vec2& max_world) const;

  CellIndex ToCell(const Vec2& p_world) const {
    return {static_cast<int>(std::floor((p_world.x() - origin_.x()) / options_.resolution_m)),
            static_cast<int>(std::floor((p_world.y() - origin_.y()) / options_.resolution_m))};
  }
  Vec2 ToWorld(const CellIndex& c) const {  // cell centre
    return origin_ + options_.resolution_m * Vec2(c.ix + 0.5, c.iy + 0.5);
  }
  int width() const { return width_; }
  int height() const { return height_; }
  double resolution_m() const { return options_.resolution_m; }
  const GridOptions& options() const { return options_; }
  Vec2 origin_world() const { return origin_; }
  std::size_t Index(const CellIndex& c) const {
    return static_cast<std::size_t>(c.iy) * width_ + c.ix;
  }
  std::size_t CountFlag(std::uint8_t flag) const;
  // The area of the explored cells whose centres lie inside `ring`: EP's area inside it
  // to within half a cell along both outlines (MarkExplored is given EP's polygons).
  double ExploredAreaInsideM2(const Ring2& ring) const;
  // Cells whose clearance the last UpdateTraversable recomputed (for the benchmarks).
  std::size_t last_update_cells() const { return last_update_cells_; }
  std::size_t MemoryBytes() const {
    return flags_.capacity() + clearance_m_.capacity() * sizeof(float) + traversable_.capacity();
  }

 private:
  // A rectangle of cells, [x0, x1) x [y0, y1).
  struct CellRect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    bool Empty() const { return x1 <= x0 || y1 <= y0; }
    void Extend(int x, int y);
  };
  void EnsureContains(const Vec2& min_world, const Vec2& max_world);
  // Calls fn(ix, iy) for every cell of the grid whose centre is inside the rings
  // (even-odd).
  template <typename CellFn>
  void ForEachCellInside(const std::vector<Ring2>& rings, CellFn&& fn) const;
  void Changed(std::uint8_t old_flags, std::uint8_t new_flags, int ix, int iy);
  // Recomputes the clearance of the cells of `r` from the occupied cells within
  // clearance_cap_m of it, and the traversable mask of `r`.
  void RecomputeClearance(const CellRect& r);
  void RecomputeTraversable(const CellRect& r);
  GridOptions options_;
  Vec2 origin_ = Vec2::Zero();  // world position of cell (0, 0)'s lower-left corner
  int width_ = 0;
  int height_ = 0;
  std::vector<std::uint8_t> flags_;
  std::vector<float> clearance_m_;  // distance to nearest occupied cell
  std::vector<std::uint8_t> traversable_;
  // What changed since the last UpdateTraversable: cells newly occupied, cells newly
  // explored, and the cells a growth added (their clearance is not known yet).
  CellRect new_occupied_, new_explored_;
  std::vector<CellRect> new_cells_;
  bool layers_valid_ = false;  // clearance_m_ and traversable_ match the grid's layout
  bool last_require_explored_ = true;
  std::size_t last_update_cells_ = 0;
};

}  // namespace roomex

// The second room detector, on the explored occupancy grid, for the rooms Algorithm 1
// (stages/rooms.h) cannot close: open cubicles, walls hidden behind tall furniture,
// ragged scan-derived walls, doorways wider than its λ. It is a distance-transform
// segmentation, as the offline segmenters do (Bormann et al. 2016), run on what the
// robot has explored:
//   1. free = explored and not a wall (the high room band's returns: furniture below
//      it does not bound rooms); the clearance of every free cell, its distance to the
//      nearest wall or unexplored cell;
//   2. a watershed of the clearance: the free cells are flooded from the highest
//      clearance down, each joining the basin of its highest flooded neighbour. Where
//      two basins meet at a saddle, they stay two rooms if the lower one's peak is a
//      room's: above half a doorway while the saddle is below it (a door, or any
//      passage narrower than door_width_m), or at least min_prominence_m above the
//      saddle (rooms whose whole front is open onto a corridor, wide openings between
//      halls); otherwise they merge. Basins smaller than A_min join the neighbour they
//      share the longest border with, so the regions tile the explored free space;
//   3. a region is a new room when it holds at least A_min outside the known rooms; its
//      polygon is the outline of those cells (spurs and necks of one cell opened away),
//      simplified to within 1.5 cells (more if needed for a simple polygon).
// Online, only closed regions count (no free cell of theirs touches unexplored space or
// the window's edge: nothing more can be learnt about their extent); at the end of the
// exploration, every region does, so that every explored cell ends in a room.
#pragma once

#include <unordered_map>
#include <vector>

#include "stages/grid.h"
#include "stages/rooms.h"
#include "stages/types.h"

namespace roomex {

struct GridRoomsOptions {
  bool enabled = true;             // run the grid detector after Algorithm 1
  double door_width_m = 0.0;       // passages narrower than this separate rooms; 0 = λ
  double min_area_m2 = 0.0;        // smallest new room; 0 = A_min
  double min_new_fraction = 0.6;   // of a region's cells outside the known rooms
  // Two regions joined by an opening wider than a door are two rooms when each one's
  // clearance peaks at least this far above the opening's (0 = doors only).
  double min_prominence_m = 0.2;
  // ... unless both are long and thin where they meet: stretches of one corridor whose
  // width changes (a cabinet, a niche). At the opening's clearance s, a region's cells
  // above s cover about length x 2 (peak - s); when that length is at least this many
  // times the width for both, they are one room (0 = off). Measured on the 20 IPA maps:
  // 2 / 3 / 4 / 8 / off gave plain recall 0.944 / 0.939 / 0.936 / 0.933 / 0.931 and
  // precision 0.943 / 0.945 / 0.947 / 0.947 / 0.947 (furnished recall 0.906 / 0.901 /
  // 0.896 / 0.895 / 0.895, mean IoU highest at 4).
  double corridor_elongation = 4.0;
  // What bounds a room: true = the walls of the high room band (cells marked kWall) and
  // unexplored space, so that furniture below the band does not cut rooms apart; false =
  // every obstacle of the planner's grid.
  bool walls_only = true;
  double simplify_cells = 1.5;     // outline simplification tolerance, in cells
  // The segmentation's cell: the grid's cells are pooled to about this size. 0.1 m
  // does a quarter of the work of the grid's 0.05 m (room detection per scan on the 20
  // IPA maps 7 / 35 ms median / p95 instead of 16 / 87) but pooled walls are thicker and
  // recall drops (plain 0.923 -> 0.896, furnished 0.866 -> 0.835): the grid's own cell
  // is the default.
  double cell_m = 0.05;
  // Online, only the grid within this distance of the robot (in x and in y) is looked
  // at, so that the cost per scan does not grow with the building; a region cut by the
  // window's edge counts as open (it waits for a later scan or the final pass, which
  // looks at the whole grid). 0 = the whole grid every time.
  double window_m = 15.0;
  // At the end, each room's outline is grown over the furniture that stands in it
  // (wardrobes, shelves and desks against its walls, which the scans see as walls): the
  // measured obstacles within this distance of it and the unseen space they enclose
  // there, in no other room; not when that would enclose A_min or more. 0 = no growing.
  double furniture_reach_m = 1.0;
  // A loop of Algorithm 1 in which the watershed finds two or more rooms (RoomsInside)
  // is not a room: the grid detector finds its parts. Such loops close across an aisle
  // narrower than λ (cubicles facing each other). On the 20 IPA maps: plain precision
  // 0.947 -> 0.951, furnished 0.938 -> 0.944, mean IoU 0.850 -> 0.859 / 0.798 -> 0.810,
  // recall 0.936 / 0.896 -> 0.936 / 0.895.
  bool check_wall_loops = true;
  // At the end, a patch of explored space in no room that is a room's size and a passage
  // the robot can drive is a room (LeftoverRooms). Its width was half a door (λ / 2 from
  // the edge) until narrow corridors between rooms (1.2 m in lab_b) stayed in no room: a
  // cell the robot's radius (grid.robot_radius_m, at most λ / 2) from the edge gave, on
  // the 20 IPA maps, plain P / R 0.951 / 0.939 -> 0.952 / 0.940, furnished 0.946 / 0.900
  // -> 0.946 / 0.901 (only lab_b changed: R 0.909 -> 0.923, 0.888 -> 0.903).
  bool leftover_rooms = true;
  // At the end, neighbouring rooms that are stretches of one corridor become one
  // (CorridorStretches; online, the window and the rooms known by then cut a corridor
  // into the stretches seen at the time): an opening between them (a connected piece of
  // their seam; two doors are two openings) is wider than a door (the door width, or
  // rooms.collinear_door_m where it is wider: Algorithm 1 closes loops across both) and
  // spans each one's whole width (within the opening's width of it, neither's clearance
  // exceeds (1 + merge_max_widening) x half the opening: a room open onto a corridor is
  // wider than its opening, a hall opens up), and each covers at least
  // merge_min_elongation x the opening's width squared (a corridor runs on; a short stub
  // does not count). 0 = never merge. Measured on the 20 IPA maps (plain / furnished P
  // and R; mean IoU): 3 and 0.2: P 0.951 / 0.946, R 0.939 / 0.900, IoU 0.864 / 0.815
  // (no merging: 0.951 / 0.945, 0.938 / 0.898, 0.865 / 0.815). Looser ones, measured on
  // a first version whose merged outline took a 0.15 m band more: 2 and 0.2 gave IoU
  // 0.860 / 0.811, 3 and 0.55 IoU 0.860 / 0.780 (rooms merged into corridors).
  double merge_min_elongation = 3.0;
  double merge_max_widening = 0.2;
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("enabled", enabled);
    v("door_width_m", door_width_m);
    v("min_area_m2", min_area_m2);
    v("min_new_fraction", min_new_fraction);
    v("min_prominence_m", min_prominence_m);
    v("corridor_elongation", corridor_elongation);
    v("walls_only", walls_only);
    v("simplify_cells", simplify_cells);
    v("cell_m", cell_m);
    v("window_m", window_m);
    v("furniture_reach_m", furniture_reach_m);
    v("check_wall_loops", check_wall_loops);
    v("leftover_rooms", leftover_rooms);
    v("merge_min_elongation", merge_min_elongation);
    v("merge_max_widening", merge_max_widening);
  }
  void Validate() const;           // throws std::invalid_argument naming the field
};

// Rooms that are one room: `rooms` are indices into the rooms given, the lowest id
// first; `polygon` covers them all.
struct RoomMerge {
  std::vector<int> rooms;
  Ring2 polygon;
  double area_m2 = 0.0;
  double opening_m = 0.0;  // the narrowest opening that joined two of them
};

// RoomsInside's answers by fingerprint; at most kMaxAnswers (then it starts over).
struct RoomsInsideMemo {
  static constexpr std::size_t kMaxAnswers = 4096;
  std::unordered_map<std::uint64_t, int> answers;
  std::size_t hits = 0;  // answers given from it
};

class GridRoomDetector {
 public:
  // `rooms` gives λ and A_min where the grid options leave them 0.
  GridRoomDetector(const GridRoomsOptions& options, const RoomsOptions& rooms);
  // New rooms (polygon, area, bbox, cuboid; no id) in the explored grid that the `known`
  // rooms do not cover. `closed_only`: only regions that touch no unexplored cell.
  std::vector<Room> Run(const OccupancyGrid& grid, const std::vector<Room>& known,
                        bool closed_only) const {
    return Run(grid, known, closed_only, Eigen::AlignedBox2d());
  }
  // The same within `window_world` of the grid (empty: all of it); a region that
  // reaches the window's edge is open.
  std::vector<Room> Run(const OccupancyGrid& grid, const std::vector<Room>& known,
                        bool closed_only, const Eigen::AlignedBox2d& window_world) const;
  // How many rooms the watershed finds in the explored free space inside `loop` (regions
  // of at least A_min): a loop of Algorithm 1 that closes across an aisle narrower than λ
  // holds the rooms on both sides of it.
  // `memo` (kept by the caller from scan to scan): answers given before, by a fingerprint
  // of the loop and of the free cells inside it; the same cells give the same answer
  // without the watershed (Algorithm 1 asks about the same loops scan after scan).
  int RoomsInside(const OccupancyGrid& grid, const Ring2& loop,
                  RoomsInsideMemo* memo = nullptr) const;
  // The online window around `robot_world` (empty when window_m is 0).
  Eigen::AlignedBox2d WindowAround(const Vec2& robot_world) const;
  // Grows `room` (polygon, area, box, cuboid) over the obstacles inside it (see
  // furniture_reach_m), at the grid's cell; `known`: the rooms found before it.
  void GrowOverFurniture(const OccupancyGrid& grid, const std::vector<Room>& known,
                         Room* room) const;
  // At the end of the exploration, after Run: each patch of explored free space (explored,
  // not a wall) in none of the `known` rooms that is a room's size and a passage the robot
  // can drive (A_min, and a cell the robot's radius, at most half a door, from its edge):
  // a stretch of corridor between rooms that the regions left out, because each region
  // it lay in was mostly a known room.
  std::vector<Room> LeftoverRooms(const OccupancyGrid& grid, const std::vector<Room>& known) const;

  // At the end of the exploration: the groups of `rooms` (those not merged already) that
  // are stretches of one corridor (see merge_min_elongation), each stretch joined to the
  // next by an opening wider than a door; their merged outline. A group that would close
  // around a block of rooms (a polygon has no holes) is merged without its smallest
  // stretch that opens the ring (up to 8 tried), or not at all.
  std::vector<RoomMerge> CorridorStretches(const OccupancyGrid& grid,
                                          const std::vector<Room>& rooms) const;

  double MinAreaM2() const;   // the least area of a room: min_area_m2, or A_min when it is 0

 private:
  double DoorWidthM() const;  // door_width_m, or λ when it is 0
  GridRoomsOptions options_;
  RoomsOptions rooms_;
};

// The explored free area (explored, not a wall) that lies in none of `rooms`, in m^2:
// what the rooms leave out of the explored map (every explored cell should end in a
// room).
double ExploredAreaOutsideRoomsM2(const OccupancyGrid& grid, const std::vector<Room>& rooms);

}  // namespace roomex

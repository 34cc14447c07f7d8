// Everything the pipeline can be configured with, in one struct of the stages' own
// options; configs/*.yaml map onto it (io/config/config.h), one section per member.
#pragma once

#include <string>
#include <vector>

#include "stages/dense.h"
#include "stages/grid.h"
#include "stages/grid_rooms.h"
#include "stages/nbv2d.h"
#include "stages/nbv3d.h"
#include "stages/plan.h"
#include "stages/polygon.h"
#include "stages/reach.h"
#include "stages/register.h"
#include "stages/room_entry.h"
#include "stages/rooms.h"
#include "stages/sensor.h"
#include "stages/slice.h"
#include "stages/vectorize.h"
#include "stages/voxel.h"

namespace roomex {

enum class ExploreMode { k2d, kRooms, kGlobal3d };
const char* ToString(ExploreMode m);
bool ParseExploreMode(const std::string& s, ExploreMode* out);
inline std::vector<EnumChoice<ExploreMode>> EnumChoices(ExploreMode) {
  return {{"2d", ExploreMode::k2d}, {"rooms", ExploreMode::kRooms},
          {"global3d", ExploreMode::kGlobal3d}};
}

struct ExploreOptions {
  // rooms: 2D until a room is detected, 3D inside it until done, then 2D again;
  // 2d: the 2D planner alone; global3d: one voxel model over everything explored.
  ExploreMode mode = ExploreMode::kRooms;
  // Stop after this many scans; 0: no fixed limit, the run ends when it is done (the
  // stall guard below ends a stall) or at the ceiling ScanLimit gives, which grows with
  // the explored area, so that no building is cut short by a default.
  int max_scans = 0;
  double auto_scans_per_m2 = 0.5;       // max_scans 0: 200 + this many scans per m^2 explored
  int max_scans_per_room = 12;          // a room is closed after this many 3D views
  // rooms mode: explore each detected room in 3D. Off, rooms are only detected (the
  // paper's own test of room detection, section 3, with "3D exploration disabled").
  bool rooms_in_3d = true;
  // Loops: a 2D goal chosen this many times (within nbv2d.visited_radius_m of the same
  // spot) while the robot never scanned there is given up, as an unreachable one is.
  int max_goal_repeats = 3;
  // Stalls: after this many scans in a row on 2D goals that together added less than
  // stall_min_area_m2 to the explored area, the frontiers left are given up and the
  // exploration ends done, naming them (0 = off).
  int stall_scans = 12;
  double stall_min_area_m2 = 0.5;
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("mode", mode);
    v("max_scans", max_scans);
    v("auto_scans_per_m2", auto_scans_per_m2);
    v("max_scans_per_room", max_scans_per_room);
    v("rooms_in_3d", rooms_in_3d);
    v("max_goal_repeats", max_goal_repeats);
    v("stall_scans", stall_scans);
    v("stall_min_area_m2", stall_min_area_m2);
  }
  // The scans a run may take once `explored_area_m2` is explored: max_scans, or with
  // max_scans 0, 200 + auto_scans_per_m2 per m^2 (a building's scans grow with its area;
  // a run that stops adding area is ended by the stall guard well before), at most
  // kMaxScansCeiling.
  int ScanLimit(double explored_area_m2) const;
  static constexpr int kMaxScansCeiling = 100000;
  void Validate() const;
};

// One member per config section; the section's key is the member's name.
struct PipelineOptions {
  SensorOptions sensor;
  RegisterOptions registration;  // config section "register"
  SliceOptions slice;
  VectorizeOptions vectorize;
  PolygonOptions polygon;
  GridOptions grid;
  PlanOptions plan;
  Nbv2dOptions nbv2d;
  RoomsOptions rooms;
  GridRoomsOptions grid_rooms;
  VoxelOptions voxel;
  BodyOptions body;
  Nbv3dOptions nbv3d;
  RoomEntryOptions room_entry;
  DenseOptions dense;
  ExploreOptions explore;
  // Every section by its key, sensor first (a sensor may be a file of its own).
  template <typename Visitor>
  void VisitSections(Visitor&& v) {
    v("sensor", sensor);
    v("register", registration);
    v("slice", slice);
    v("vectorize", vectorize);
    v("polygon", polygon);
    v("grid", grid);
    v("plan", plan);
    v("nbv2d", nbv2d);
    v("rooms", rooms);
    v("grid_rooms", grid_rooms);
    v("voxel", voxel);
    v("body", body);
    v("nbv3d", nbv3d);
    v("room_entry", room_entry);
    v("dense", dense);
    v("explore", explore);
  }
  void Validate() const;  // throws std::invalid_argument naming the field
};

}  // namespace roomex

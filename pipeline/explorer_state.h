// What the explorer knows after each scan: the maps, the rooms and the 3D model of the
// room being explored. The recipe (pipeline/explorer.cc) and the mode policies
// (pipeline/modes.h) read and update it; nothing else does.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "pipeline/options.h"
#include "pipeline/scan_store.h"

namespace roomex {

// Where a room stands in the rooms mode.
struct RoomProgress {
  enum class Status { kPending, kActive, kDone, kUnreachable };
  // Why a room's 3D phase ended (kOpen while it has not).
  enum class ClosedBecause {
    kOpen,
    kBelowVmin,       // the best candidate saw fewer than V_min voxels (best_visible_at_end)
    kNoCandidate,     // no candidate position passed the checks (PP = 0)
    kNoScannerLayer,  // the room's box holds no layer at the scanner's height
    kScanLimit,       // explore.max_scans_per_room 3D scans were taken
    kCannotEnter,     // no reachable position inside the room (it was never entered)
    kModelTooLarge,   // its cuboid spans more than voxel.max_voxels (no 3D phase)
  };
  Status status = Status::kPending;
  int scans_3d = 0;               // scans taken on its 3D goals
  int replans_3d = 0;             // 3D goals given up because the robot could not reach them
  int entry_attempts = 0;         // goals issued to enter it (room_entry.max_attempts at most)
  int scans_integrated = 0;       // scans whose rays built its model
  int unseen_at_start = -1;       // U when its model was built
  int unseen_at_end = -1;         // U when it was closed
  int potential_seen_at_end = -1; // PS when it was closed (union over all candidates)
  int best_visible_at_end = -1;   // the best single candidate's gain then (V_min applies)
  int undersampled_at_end = -1;   // density criterion: surface voxels not sampled finely
  int surface_at_end = -1;        // enough when it was closed, of this many
  std::size_t model_bytes = 0;    // its voxel model's memory when it was closed
  ClosedBecause closed_because = ClosedBecause::kOpen;
};
const char* ToString(RoomProgress::Status s);
const char* ToString(RoomProgress::ClosedBecause c);
// The reason a 3D planner's answer gives for closing a room.
RoomProgress::ClosedBecause ClosedBecauseOf(Nbv3dResult::Outcome o);

// Called when a room is closed, before its model is released (for exports).
using RoomDoneFn = std::function<void(const Room&, const VoxelModel&, const Nbv3dResult&)>;

// A goal the explorer stopped pursuing, and why (the report lists them).
struct GivenUpGoal {
  Vec2 goal_world = Vec2::Zero();
  int scan_id = 0;       // the last scan before it was given up
  std::string why;       // "unreachable: <the robot's answer>", "loop: ...", "stall: ..."
};

struct ExplorerState {
  ExplorationPolygon ep;
  OccupancyGrid grid;
  WallMap walls;                      // A: real high-band edges of all scans
  std::vector<Room> rooms;            // detected so far, in order
  std::vector<RoomProgress> progress; // one per room
  std::size_t rooms_grown = 0;        // rooms [0, rooms_grown) grown over their furniture
  ScanStore store;
  MeasurementPolygon last_polygon;
  std::vector<Vec2> visited;          // scan positions so far
  std::vector<GivenUpGoal> given_up;  // goals given up (unreachable, loops, stalls), with why
  // 2D goal spots that would see less than nbv2d.min_gain_m2 of unexplored space (what
  // a spot sees only shrinks): their rays are not cast again.
  std::vector<Vec2> no_gain;
  // Loop guard: 2D goals chosen so far and how often each spot was chosen.
  std::vector<std::pair<Vec2, int>> goals_chosen;
  // Stall guard: scans in a row on 2D goals, and the explored area before the first.
  int stall_scans = 0;
  double stall_start_area_m2 = 0.0;
  bool last_goal_2d = false;          // the last decision was a 2D goal
  // What room detection last looked at: A's revision and EP's area. A scan that changes
  // neither (a 3D view inside a known room) cannot close a new room.
  std::size_t rooms_walls_revision = static_cast<std::size_t>(-1);
  double rooms_area_m2 = -1.0;
  // Loops of Algorithm 1 turned down for too little explored space inside: a loop's
  // key (its vertices, in any order) -> {its explored m^2, EP's m^2 then}. Its explored
  // part cannot have grown by more than EP has since, so while that bound stays below
  // the loop's need, the exact intersection is not computed again. At most
  // kMaxLoopsRemembered entries (then it starts over).
  static constexpr std::size_t kMaxLoopsRemembered = 4096;
  std::unordered_map<std::uint64_t, std::pair<double, double>> loops_short_of_explored;
  // How many rooms the watershed found inside the loops it was asked about, by the free
  // cells inside them (GridRoomDetector::RoomsInside).
  RoomsInsideMemo rooms_inside;
  // The same for the final pass over the whole grid (run again only when they changed).
  std::size_t final_walls_revision = static_cast<std::size_t>(-1);
  double final_area_m2 = -1.0;
  // ... and of the corridor merge at the end (it runs again only if they changed).
  std::size_t merge_walls_revision = static_cast<std::size_t>(-1);
  double merge_area_m2 = -1.0;
  Vec2 robot_xy = Vec2::Zero();
  int active_room = -1;
  bool pending_3d_goal = false;       // the last decision was a 3D goal of active_room
  std::unique_ptr<VoxelModel> model;  // the active room's (rooms) or global3d's
  std::size_t peak_voxel_bytes = 0;
  // Heap the exploration polygon has taken so far (allocated less freed while it was
  // updated; glibc's mallinfo2), and each part's largest memory (Explorer::MemoryBytes).
  long long polygon_heap_bytes = 0;
  std::map<std::string, std::size_t> peak_memory_bytes;
  RoomDoneFn on_room_done;

  ExplorerState(const PipelineOptions& o, ScanStore scans)
      : ep(o.polygon), grid(o.grid), store(std::move(scans)) {}
  // Scan positions and goals that failed: where no candidate should be placed again.
  std::vector<Vec2> Spent() const;
  void GiveUp(const Vec2& goal_world, int scan_id, std::string why) {
    given_up.push_back({goal_world, scan_id, std::move(why)});
  }
  // Where the goals given up stood: no goal is placed near them again.
  std::vector<Vec2> Unreachable() const;  // every goal given up, whatever why
  std::vector<Vec2> Blocked() const;      // those the robot could not reach ("unreachable")
};

// The explored map's extent (the 2D grid's) from the floor to above the walls.
Eigen::AlignedBox3d ExploredBoundsOf(const ExplorerState& s, const PipelineOptions& o);

}  // namespace roomex

// What the explorer knows after each scan: the maps, the rooms and the 3D model of the
// room being explored. The recipe (pipeline/explorer.cc) and the mode policies
// (pipeline/modes.h) read and update it; nothing else does.
#pragma once

#include <functional>
#include <memory>
#include <string>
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
  int scans_integrated = 0;       // scans whose rays built its model
  int unseen_at_start = -1;       // U when its model was built
  int unseen_at_end = -1;         // U when it was closed
  int potential_seen_at_end = -1; // PS when it was closed (union over all candidates)
  int best_visible_at_end = -1;   // frontier voxels the best single candidate saw then
  std::size_t model_bytes = 0;    // its voxel model's memory when it was closed
  ClosedBecause closed_because = ClosedBecause::kOpen;
};
const char* ToString(RoomProgress::Status s);
const char* ToString(RoomProgress::ClosedBecause c);
// The reason a 3D planner's answer gives for closing a room.
RoomProgress::ClosedBecause ClosedBecauseOf(Nbv3dResult::Outcome o);

// Called when a room is closed, before its model is released (for exports).
using RoomDoneFn = std::function<void(const Room&, const VoxelModel&, const Nbv3dResult&)>;

struct ExplorerState {
  ExplorationPolygon ep;
  OccupancyGrid grid;
  WallMap walls;                      // A: real high-band edges of all scans
  std::vector<Room> rooms;            // detected so far, in order
  std::vector<RoomProgress> progress; // one per room
  ScanStore store;
  MeasurementPolygon last_polygon;
  std::vector<Vec2> visited;          // scan positions so far
  std::vector<Vec2> unreachable;      // goals the robot could not reach
  Vec2 robot_xy = Vec2::Zero();
  int active_room = -1;
  bool pending_3d_goal = false;       // the last decision was a 3D goal of active_room
  std::unique_ptr<VoxelModel> model;  // the active room's (rooms) or global3d's
  std::size_t peak_voxel_bytes = 0;
  RoomDoneFn on_room_done;

  ExplorerState(const PipelineOptions& o, ScanStore scans)
      : ep(o.polygon), grid(o.grid), store(std::move(scans)) {}
  // Scan positions and goals that failed: where no candidate should be placed again.
  std::vector<Vec2> Spent() const;
};

// The explored map's extent (the 2D grid's) from the floor to above the walls.
Eigen::AlignedBox3d ExploredBoundsOf(const ExplorerState& s, const PipelineOptions& o);

}  // namespace roomex

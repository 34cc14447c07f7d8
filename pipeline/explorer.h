// The executive: one scan in, one decision out. The per-scan recipe reads top to
// bottom in Explorer::ProcessScan:
//   register -> slice -> vectorize -> polygon -> grid -> rooms -> voxel -> dense -> decide
// The mode (2d / rooms / global3d) is a policy object (pipeline/modes.h) that owns the
// rooms, voxel and 3D decision steps; the state they share is pipeline/explorer_state.h.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/explorer_state.h"
#include "pipeline/modes.h"
#include "pipeline/options.h"
#include "pipeline/scan_store.h"

namespace roomex {

// Wall-clock time of each stage for one scan.
using StageTimes = std::map<std::string, double>;  // stage name -> milliseconds

struct Decision {
  enum class Kind { kGoal, kExplorationDone };
  enum class Planner { k2d, k3d };
  Kind kind = Kind::kExplorationDone;
  Planner planner = Planner::k2d;     // which planner chose the goal
  int scan_id = 0;
  ExploreMode mode = ExploreMode::k2d;
  Pose2 goal;                         // valid when kind == kGoal
  int room = -1;                      // the room being explored in 3D, or -1
  bool has_nbv3d = false;             // nbv3d holds this scan's 3D planning
  Nbv3dResult nbv3d;                  // U, PP, PS and the 3D candidates
  std::vector<int> rooms_done;        // rooms closed with this scan
  Nbv2dResult nbv2d;                  // candidates with both terms of eq. 3
  std::vector<JumpEdge> jump_edges;   // of EP, longer than Δr
  int open_jump_edges = 0;            // of those, frontiers with unknown space behind
  double explored_area_m2 = 0.0;
  std::vector<Room> new_rooms;        // rooms detected with this scan (rooms mode)
  std::string note;                   // why (e.g. a rejected polygon)
  bool scan_refused = false;          // the scan did not enter the map (see CheckScan)
  int far_points_dropped = 0;         // returns beyond the sensor's range, dropped
  // The pose the scan entered the map with (registration.T_world_sensor) and how it was
  // found (status kDisabled: the reported pose as it came).
  RegisterResult registration;
  StageTimes times_ms;
};
const char* ToString(Decision::Kind k);
const char* ToString(Decision::Planner p);

class Explorer {
 public:
  // Coordinates beyond this are refused outright (UTM coordinates are well inside).
  static constexpr double kMaxCoordinateM = 1e7;
  // `scan_store_dir`: where the scan store keeps points on disk ("" = in memory).
  explicit Explorer(const PipelineOptions& options, const std::string& scan_store_dir = "");
  // With a store whose points live elsewhere (see ScanStore::PointLoader).
  Explorer(const PipelineOptions& options, ScanStore scans);
  ~Explorer();

  // Why `scan` cannot enter the map, or "" when it can: a pose that is not finite and
  // rigid, or one so far from the map that the grid would outgrow grid.max_cells. A
  // refused scan changes nothing; ProcessScan answers it with a replan on the map as it is.
  std::string CheckScan(const Scan& scan) const;
  // The part of CheckScan that needs no map (for a server checking a scan before it is
  // journaled and acknowledged): the pose finite, rigid and within kMaxCoordinateM.
  static std::string CheckPose(const Scan& scan);
  // CheckScan against a map that covers `map_box_world` (empty: no map yet), for a
  // caller that cannot read the explorer (another thread). The map only grows, so a scan
  // this accepts against an older box may still be refused later, never the reverse.
  static std::string CheckScanNear(const Scan& scan, const PipelineOptions& options,
                                   const Eigen::AlignedBox2d& map_box_world);
  // The explored map's extent in the world plane (empty before the first scan).
  Eigen::AlignedBox2d MapBox() const;
  // Runs the recipe on one scan and decides where to go next. Returns beyond the sensor's
  // range (a spurious far echo) are dropped and counted first.
  Decision ProcessScan(const Scan& scan);
  // The decision on the map as it is, without a new scan (after a scan that could not be
  // used); `note` says why.
  Decision Replan(int scan_id, const std::string& note) { return Decide(scan_id, {}, note); }
  // Forget a goal the robot reported it cannot reach; returns the next best decision
  // for the same map (or done when nothing is left).
  // `why` (the robot's answer, say "no_path") is kept with it for the report.
  Decision GoalUnreachable(const Vec2& goal_world, const std::string& why = "");
  // Goals given up (unreachable, loops, stalls), with why, in order.
  const std::vector<GivenUpGoal>& given_up() const { return s_.given_up; }

  const ExplorationPolygon& exploration_polygon() const { return s_.ep; }
  const OccupancyGrid& grid() const { return s_.grid; }
  const ScanStore& scans() const { return s_.store; }
  const MeasurementPolygon& last_measurement_polygon() const { return s_.last_polygon; }
  const std::vector<Room>& rooms() const { return s_.rooms; }
  const std::vector<RoomProgress>& room_progress() const { return s_.progress; }
  const DenseModel& dense() const { return dense_; }
  // The dense model's tiles spill to `store` while the robot is away (not owned; null:
  // all in memory).
  void SetDenseTileStore(DenseTileStore* store) { dense_.SetTileStore(store); }
  // The explored map's extent (the 2D grid's) from the floor to above the walls.
  Eigen::AlignedBox3d ExploredBounds() const;
  // The voxel model in memory now (the active room's, or the global one), or null.
  const VoxelModel* voxel_model() const { return s_.model.get(); }
  // Largest voxel-model memory held at any time.
  std::size_t peak_voxel_bytes() const { return s_.peak_voxel_bytes; }
  // Memory by part now, in bytes: dense_model (its tiles in memory), voxel_model,
  // grid, exploration_polygon (the heap its updates kept), scan_store, walls_and_rooms,
  // registration_map;
  // and each part's largest after any scan.
  std::map<std::string, std::size_t> MemoryBytes() const;
  const std::map<std::string, std::size_t>& peak_memory_bytes() const {
    return s_.peak_memory_bytes;
  }
  // Called when a room is closed, before its model is released (for exports).
  using RoomDoneFn = roomex::RoomDoneFn;
  void OnRoomDone(RoomDoneFn fn) { s_.on_room_done = std::move(fn); }
  const WallMap& walls() const { return s_.walls; }
  const PipelineOptions& options() const { return options_; }

 private:
  void UpdatePolygon(const Scan& scan, const SliceResult& slice, const Segments& segments,
                     std::string* note);
  void UpdateGrid(const SliceResult& slice);
  // `after_scan`: the decision follows a new scan (the loop and stall guards count it).
  Decision Decide(int scan_id, StageTimes times, const std::string& note,
                  bool after_scan = false);
  // How often a 2D goal near `goal_world` has been chosen, this time included.
  int CountChoice(const Vec2& goal_world);

  PipelineOptions options_;
  Registration registration_;
  Slice slice_;
  Vectorize vectorize_;
  Nbv2d nbv2d_;
  RoomDetector room_detector_;
  GridRoomDetector grid_room_detector_;
  Nbv3d nbv3d_;
  RoomEntry room_entry_;
  DenseModel dense_;
  ModeStages stages_;
  std::unique_ptr<ModePolicy> mode_;
  ExplorerState s_;
};

}  // namespace roomex

// The executive: one scan in, one decision out. The per-scan recipe reads top to
// bottom in Explorer::ProcessScan: slice -> vectorize -> polygon -> grid -> decide.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/scan_store.h"
#include "stages/grid.h"
#include "stages/nbv2d.h"
#include "stages/plan.h"
#include "stages/polygon.h"
#include "stages/rooms.h"
#include "stages/sensor.h"
#include "stages/slice.h"
#include "stages/vectorize.h"

namespace roomex {

enum class ExploreMode { k2d, kRooms, kGlobal3d };
const char* ToString(ExploreMode m);
bool ParseExploreMode(const std::string& s, ExploreMode* out);

struct ExploreOptions {
  ExploreMode mode = ExploreMode::k2d;  // which planner decides
  int max_scans = 200;                  // stop after this many scans
  void Validate() const;
};

// Everything the pipeline can be configured with; configs/*.yaml map onto this.
struct PipelineOptions {
  SensorOptions sensor;
  SliceOptions slice;
  VectorizeOptions vectorize;
  PolygonOptions polygon;
  GridOptions grid;
  PlanOptions plan;
  Nbv2dOptions nbv2d;
  RoomsOptions rooms;
  ExploreOptions explore;
  void Validate() const;  // throws std::invalid_argument naming the field
};

// Wall-clock time of each stage for one scan.
using StageTimes = std::map<std::string, double>;  // stage name -> milliseconds

struct Decision {
  enum class Kind { kGoal, kExplorationDone };
  Kind kind = Kind::kExplorationDone;
  int scan_id = 0;
  ExploreMode mode = ExploreMode::k2d;
  Pose2 goal;                         // valid when kind == kGoal
  Nbv2dResult nbv2d;                  // candidates with both terms of eq. 3
  std::vector<JumpEdge> jump_edges;   // of EP, longer than Δr
  int open_jump_edges = 0;            // of those, frontiers with unknown space behind
  double explored_area_m2 = 0.0;
  std::vector<Room> new_rooms;        // rooms detected with this scan (rooms mode)
  std::string note;                   // why (e.g. a rejected polygon)
  StageTimes times_ms;
};
const char* ToString(Decision::Kind k);

class Explorer {
 public:
  explicit Explorer(const PipelineOptions& options);
  ~Explorer();

  // Runs the recipe on one scan and decides where to go next.
  Decision ProcessScan(const Scan& scan);
  // Forget a goal the robot reported it cannot reach; returns the next best decision
  // for the same map (or done when nothing is left).
  Decision GoalUnreachable(const Vec2& goal_world);

  const ExplorationPolygon& exploration_polygon() const { return ep_; }
  const OccupancyGrid& grid() const { return grid_; }
  const ScanStore& scans() const { return store_; }
  const MeasurementPolygon& last_measurement_polygon() const { return last_polygon_; }
  const std::vector<Room>& rooms() const { return rooms_; }
  const WallMap& walls() const { return walls_; }
  const PipelineOptions& options() const { return options_; }

 private:
  Decision Decide(int scan_id, StageTimes times, const std::string& note);

  PipelineOptions options_;
  Slice slice_;
  Vectorize vectorize_;
  ExplorationPolygon ep_;
  OccupancyGrid grid_;
  Nbv2d nbv2d_;
  RoomDetector room_detector_;
  WallMap walls_;                   // A: real high-band edges of all scans
  std::vector<Room> rooms_;         // detected so far, in order
  ScanStore store_;
  MeasurementPolygon last_polygon_;
  std::vector<Vec2> visited_;       // scan positions so far
  std::vector<Vec2> unreachable_;   // goals the robot could not reach
  Vec2 robot_xy_ = Vec2::Zero();
};

}  // namespace roomex

#include "pipeline/explorer.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

namespace roomex {
namespace {
class Stopwatch {
 public:
  double LapMs() {
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - last_).count();
    last_ = now;
    return ms;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};
}  // namespace

const char* ToString(ExploreMode m) {
  switch (m) {
    case ExploreMode::k2d: return "2d";
    case ExploreMode::kRooms: return "rooms";
    case ExploreMode::kGlobal3d: return "global3d";
  }
  return "?";
}

bool ParseExploreMode(const std::string& s, ExploreMode* out) {
  if (s == "2d") *out = ExploreMode::k2d;
  else if (s == "rooms") *out = ExploreMode::kRooms;
  else if (s == "global3d") *out = ExploreMode::kGlobal3d;
  else return false;
  return true;
}

const char* ToString(Decision::Kind k) {
  return k == Decision::Kind::kGoal ? "goal" : "exploration_done";
}

void ExploreOptions::Validate() const {
  if (max_scans < 1 || max_scans > 100000)
    throw std::invalid_argument("explore.max_scans: must be in [1, 100000]");
}

void PipelineOptions::Validate() const {
  sensor.Validate();
  slice.Validate();
  vectorize.Validate();
  polygon.Validate();
  grid.Validate();
  plan.Validate();
  nbv2d.Validate();
  rooms.Validate();
  explore.Validate();
  if (nbv2d.candidate_distance_m <= sensor.min_range_m)
    throw std::invalid_argument(
        "nbv2d.candidate_distance_m: must exceed sensor.min_range_m (paper section 2)");
}

Explorer::Explorer(const PipelineOptions& options)
    : options_(options),
      slice_(options.slice),
      vectorize_(options.vectorize),
      ep_(options.polygon),
      grid_(options.grid),
      nbv2d_(options.nbv2d, options.sensor.max_range_m),
      room_detector_(options.rooms) {
  options_.Validate();
}

Explorer::~Explorer() = default;

Decision Explorer::ProcessScan(const Scan& scan) {
  StageTimes times;
  Stopwatch watch;
  std::string note;
  store_.Add(scan);
  robot_xy_ = scan.T_world_sensor.translation().head<2>();
  visited_.push_back(robot_xy_);
  times["store"] = watch.LapMs();

  const SliceResult slice = slice_.Run(scan);
  times["slice"] = watch.LapMs();
  if (slice.dropped_nonfinite > 0)
    note += "scan " + std::to_string(scan.id) + ": dropped " +
            std::to_string(slice.dropped_nonfinite) + " non-finite points; ";
  if (slice.status != StageStatus::kOk || slice.scanner_band.ValidCount() < 3) {
    note += "scan " + std::to_string(scan.id) + ": no returns at scanner height, map unchanged";
    return Decide(scan.id, std::move(times), note);
  }

  const Segments segments = vectorize_.Run(slice.scanner_band);
  times["vectorize"] = watch.LapMs();

  last_polygon_ = BuildMeasurementPolygon(slice.scanner_band, segments, options_.polygon);
  std::string error;
  if (ep_.Add(last_polygon_, &error) != StageStatus::kOk) {
    // Fall back to the returns alone (a star polygon, simple by construction).
    note += "scan " + std::to_string(scan.id) + ": " + error + "; used the raw profile; ";
    last_polygon_ = BuildMeasurementPolygon(slice.scanner_band, Segments{}, options_.polygon);
    if (ep_.Add(last_polygon_, &error) != StageStatus::kOk)
      note += "raw profile rejected too: " + error + "; ";
  }
  times["polygon"] = watch.LapMs();

  // Room detection (section 3) runs after every scan, before next-view planning: the
  // high band's real edges join A, then Algorithm 1 looks for rooms not yet known.
  std::vector<Room> found;
  if (options_.explore.mode == ExploreMode::kRooms) {
    for (const LineSegment& l : vectorize_.Run(slice.room_band).lines) walls_.Add(l.seg);
    // A loop is a room only where the robot has seen free space: this rejects loops
    // around the inside of a thick wall.
    auto explored_inside = [this](const Ring2& loop) {
      return ep_.IntersectionAreaM2(loop) >=
             options_.rooms.min_explored_fraction * std::abs(SignedArea(loop));
    };
    Room room;
    while (room_detector_.Detect(walls_.lines(), rooms_, &room, explored_inside)) {
      room.id = static_cast<int>(rooms_.size());
      room.detected_at_scan = scan.id;
      rooms_.push_back(room);
      found.push_back(room);
    }
    times["rooms"] = watch.LapMs();
  }

  grid_.MarkExplored({last_polygon_.vertices});
  grid_.MarkOccupied(slice.obstacles_world);
  grid_.UpdateTraversable();
  times["grid"] = watch.LapMs();
  Decision d = Decide(scan.id, std::move(times), note);
  d.new_rooms = std::move(found);
  return d;
}

Decision Explorer::GoalUnreachable(const Vec2& goal_world) {
  unreachable_.push_back(goal_world);
  return Decide(store_.size() > 0 ? store_.at(store_.size() - 1).id : 0, {},
                "goal unreachable, replanned");
}

Decision Explorer::Decide(int scan_id, StageTimes times, const std::string& note) {
  Stopwatch watch;
  Decision d;
  d.scan_id = scan_id;
  d.mode = options_.explore.mode;
  d.note = note;
  d.jump_edges = ep_.JumpEdges();
  d.explored_area_m2 = ep_.AreaM2();
  if (grid_.width() == 0) {  // nothing seen yet
    d.kind = Decision::Kind::kExplorationDone;
    d.note += "nothing explored";
    d.times_ms = std::move(times);
    return d;
  }
  const DistanceField distances(grid_, robot_xy_, options_.plan);
  times["plan"] = watch.LapMs();
  d.nbv2d = nbv2d_.Run(d.jump_edges, grid_, distances, visited_, unreachable_);
  times["nbv2d"] = watch.LapMs();
  for (const Candidate& c : d.nbv2d.candidates) d.open_jump_edges += c.status != Candidate::Status::kClosed;
  if (d.nbv2d.best >= 0) {
    d.kind = Decision::Kind::kGoal;
    const Vec2 g = d.nbv2d.candidates[d.nbv2d.best].position_world;
    d.goal.x_m = g.x();
    d.goal.y_m = g.y();
    d.goal.yaw_rad = std::atan2(g.y() - robot_xy_.y(), g.x() - robot_xy_.x());
  } else {
    d.kind = Decision::Kind::kExplorationDone;
  }
  d.times_ms = std::move(times);
  return d;
}

}  // namespace roomex

#include "pipeline/explorer.h"

#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "stages/ring.h"

namespace roomex {
namespace {

// Bytes the heap has handed out and not taken back (glibc), to see what a stage keeps.
long long HeapBytes() { return static_cast<long long>(mallinfo2().uordblks); }

// Times the recipe's steps: Lap(name) records the time since the previous lap.
class StageTimer {
 public:
  explicit StageTimer(StageTimes* times) : times_(times) {}
  void Lap(const char* stage) { (*times_)[stage] = Restart(); }
  double Restart() {
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - last_).count();
    last_ = now;
    return ms;
  }

 private:
  StageTimes* times_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

// The scan without finite returns farther than `range_m` (spurious far echoes, which would
// otherwise grow the maps to their extent); `*dropped` counts them.
Scan WithinRange(const Scan& scan, double range_m, int* dropped) {
  *dropped = 0;
  if (!scan.points_sensor) return scan;
  const float limit2 = static_cast<float>(range_m * range_m * 1.0201);  // 1% slack for noise
  for (const pcl::PointXYZ& p : *scan.points_sensor)
    *dropped += std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
                p.getVector3fMap().squaredNorm() > limit2;
  if (*dropped == 0) return scan;
  Scan out = scan;
  auto kept = std::make_shared<Cloud>();
  kept->reserve(scan.points_sensor->size() - *dropped);
  for (const pcl::PointXYZ& p : *scan.points_sensor)
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
          p.getVector3fMap().squaredNorm() > limit2))
      kept->push_back(p);
  kept->width = static_cast<std::uint32_t>(kept->size());
  kept->height = 1;
  out.points_sensor = kept;
  return out;
}

std::string ScanNote(int id, const std::string& what) {
  return "scan " + std::to_string(id) + ": " + what;
}

}  // namespace

const char* ToString(Decision::Kind k) {
  return k == Decision::Kind::kGoal ? "goal" : "exploration_done";
}

const char* ToString(Decision::Planner p) { return p == Decision::Planner::k2d ? "2d" : "3d"; }

Explorer::Explorer(const PipelineOptions& options, const std::string& scan_store_dir)
    : Explorer(options, ScanStore(scan_store_dir)) {}

Explorer::Explorer(const PipelineOptions& options, ScanStore scans)
    : options_(options),
      registration_(options.registration),
      slice_(options.slice),
      vectorize_(options.vectorize),
      nbv2d_(options.nbv2d, options.sensor.max_range_m),
      room_detector_(options.rooms),
      grid_room_detector_(options.grid_rooms, options.rooms),
      nbv3d_(options.nbv3d, options.sensor, options.body),
      room_entry_(options.room_entry),
      dense_(options.dense),
      stages_{options_, vectorize_, room_detector_, grid_room_detector_, nbv3d_, room_entry_},
      mode_(MakeModePolicy(options.explore.mode)),
      s_(options, std::move(scans)) {
  options_.Validate();
}

Explorer::~Explorer() = default;

std::string Explorer::CheckPose(const Scan& scan) {
  const std::string name = "scan " + std::to_string(scan.id);
  const Eigen::Matrix4d& T = scan.T_world_sensor.matrix();
  if (!T.allFinite()) return name + ": its pose is not finite";
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
    return name + ": its pose's rotation is not a rotation";
  const Vec2 xy = T.block<2, 1>(0, 3);
  if (xy.cwiseAbs().maxCoeff() > kMaxCoordinateM)
    return name + ": its pose lies " + std::to_string(xy.norm()) + " m from the origin, beyond " +
           std::to_string(kMaxCoordinateM) + " m";
  if (std::abs(T(2, 3)) > kMaxCoordinateM) return name + ": its pose's height is out of range";
  return "";
}

std::string Explorer::CheckScanNear(const Scan& scan, const PipelineOptions& o,
                                    const Eigen::AlignedBox2d& map_box_world) {
  if (std::string why = CheckPose(scan); !why.empty()) return why;
  const std::string name = "scan " + std::to_string(scan.id);
  const Vec2 xy = scan.T_world_sensor.translation().head<2>();
  // What it can add to the map lies within the sensor's range of its position.
  Eigen::AlignedBox2d box(xy - Vec2::Constant(o.sensor.max_range_m),
                          xy + Vec2::Constant(o.sensor.max_range_m));
  if (!map_box_world.isEmpty()) box.extend(map_box_world);
  const Vec2 size = box.sizes() + Vec2::Constant(2 * o.grid.margin_m);
  const double cells = (std::ceil(size.x() / o.grid.resolution_m) + 1) *
                       (std::ceil(size.y() / o.grid.resolution_m) + 1);
  if (!(cells <= o.grid.max_cells))
    return name + ": its pose (" + std::to_string(xy.x()) + ", " + std::to_string(xy.y()) +
           ") is so far from the map that the grid would need " +
           std::to_string(static_cast<long long>(std::min(cells, 9e18))) +
           " cells, more than grid.max_cells = " +
           std::to_string(static_cast<long long>(o.grid.max_cells));
  return "";
}

Eigen::AlignedBox2d Explorer::MapBox() const {
  if (s_.grid.width() == 0) return Eigen::AlignedBox2d();
  const Vec2 lo = s_.grid.origin_world();
  return Eigen::AlignedBox2d(
      lo, lo + s_.grid.resolution_m() * Vec2(s_.grid.width(), s_.grid.height()));
}

std::string Explorer::CheckScan(const Scan& scan) const {
  return CheckScanNear(scan, options_, MapBox());
}

std::map<std::string, std::size_t> Explorer::MemoryBytes() const {
  std::size_t rooms = s_.walls.MemoryBytes();
  for (const Room& r : s_.rooms) rooms += sizeof(Room) + r.polygon.capacity() * sizeof(Vec2);
  return {{"dense_model", dense_.MemoryBytes()},
          {"voxel_model", s_.model ? s_.model->MemoryBytes() : 0},
          {"grid", s_.grid.MemoryBytes()},
          {"exploration_polygon", static_cast<std::size_t>(std::max(0LL, s_.polygon_heap_bytes))},
          {"scan_store", s_.store.MemoryBytes()},
          {"walls_and_rooms", rooms},
          {"registration_map", registration_.MemoryBytes()}};
}

// The per-scan recipe: register -> slice -> vectorize -> polygon -> grid -> rooms -> voxel
// -> dense -> decide.
Decision Explorer::ProcessScan(const Scan& input) {
  StageTimes times;
  StageTimer timer(&times);
  std::string note;
  if (const std::string why = CheckScan(input); !why.empty()) {
    Decision d = Decide(input.id, std::move(times), why + "; scan refused, map unchanged; ");
    d.scan_refused = true;
    return d;
  }
  int dropped_far = 0;
  Scan scan = WithinRange(input, options_.sensor.max_range_m, &dropped_far);
  if (dropped_far > 0)
    note += ScanNote(scan.id, "dropped " + std::to_string(dropped_far) +
                                  " returns beyond the sensor's range; ");
  const RegisterResult registration = registration_.Run(scan);
  scan.T_world_sensor = registration.T_world_sensor;
  if (!registration.note.empty())
    note += ScanNote(scan.id, std::string("registration ") + ToString(registration.status) +
                                  (registration.accepted() ? ": " : ", the reported pose kept: ") +
                                  registration.note + "; ");
  timer.Lap("register");
  s_.store.Add(scan);
  // The stall guard counts scans taken on 2D goals in a row (a 3D view or a refused
  // scan breaks the run).
  if (s_.last_goal_2d) {
    if (s_.stall_scans++ == 0) s_.stall_start_area_m2 = s_.ep.AreaM2();
  } else {
    s_.stall_scans = 0;
  }
  s_.robot_xy = scan.T_world_sensor.translation().head<2>();
  s_.visited.push_back(s_.robot_xy);
  if (s_.pending_3d_goal && s_.active_room >= 0) ++s_.progress[s_.active_room].scans_3d;
  s_.pending_3d_goal = false;
  timer.Lap("store");

  const SliceResult slice = slice_.Run(scan);
  timer.Lap("slice");
  if (slice.dropped_nonfinite > 0)
    note += ScanNote(scan.id, "dropped " + std::to_string(slice.dropped_nonfinite) +
                                  " non-finite points; ");
  if (slice.status != StageStatus::kOk || slice.scanner_band.ValidCount() < 3) {
    note += ScanNote(scan.id, "no returns at scanner height, map unchanged");
    Decision d = Decide(scan.id, std::move(times), note);
    d.registration = registration;
    return d;
  }

  const Segments segments = vectorize_.Run(slice.scanner_band);
  timer.Lap("vectorize");

  const long long heap_before = HeapBytes();
  UpdatePolygon(scan, slice, segments, &note);
  s_.polygon_heap_bytes += HeapBytes() - heap_before;
  timer.Lap("polygon");

  UpdateGrid(slice);
  timer.Lap("grid");

  std::vector<Room> found;
  if (mode_->DetectRooms(stages_, slice, scan.id, &s_, &found)) timer.Lap("rooms");

  if (mode_->IntegrateVoxels(stages_, scan, &s_)) timer.Lap("voxel");
  note += mode_->TakeNote();

  dense_.Add(scan);
  timer.Lap("dense");

  for (const auto& [part, bytes] : MemoryBytes())
    s_.peak_memory_bytes[part] = std::max(s_.peak_memory_bytes[part], bytes);

  if (!found.empty()) s_.stall_scans = 0;  // a new room is progress
  Decision d = Decide(scan.id, std::move(times), note, /*after_scan=*/true);
  d.new_rooms.insert(d.new_rooms.begin(), found.begin(), found.end());
  d.far_points_dropped = dropped_far;
  d.registration = registration;
  return d;
}

void Explorer::UpdatePolygon(const Scan& scan, const SliceResult& slice,
                             const Segments& segments, std::string* note) {
  s_.last_polygon = BuildMeasurementPolygon(slice.scanner_band, segments, options_.polygon);
  std::string error;
  if (s_.ep.Add(s_.last_polygon, &error) == StageStatus::kOk) return;
  // Fall back to the returns alone (a star polygon, simple by construction).
  *note += ScanNote(scan.id, error + "; used the raw profile; ");
  s_.last_polygon = BuildMeasurementPolygon(slice.scanner_band, Segments{}, options_.polygon);
  if (s_.ep.Add(s_.last_polygon, &error) != StageStatus::kOk)
    *note += "raw profile rejected too: " + error + "; ";
}

void Explorer::UpdateGrid(const SliceResult& slice) {
  s_.grid.MarkExplored({s_.last_polygon.vertices});
  s_.grid.MarkOccupied(slice.obstacles_world);
  s_.grid.UpdateTraversable();
}

Eigen::AlignedBox3d Explorer::ExploredBounds() const { return ExploredBoundsOf(s_, options_); }

Decision Explorer::GoalUnreachable(const Vec2& goal_world, const std::string& why) {
  const int scan_id = s_.store.size() > 0 ? s_.store.Meta(s_.store.size() - 1).id : 0;
  s_.GiveUp(goal_world, scan_id, "unreachable" + (why.empty() ? "" : ": " + why));
  if (s_.pending_3d_goal && s_.active_room >= 0) ++s_.progress[s_.active_room].replans_3d;
  s_.pending_3d_goal = false;
  return Decide(scan_id, {}, "goal unreachable, replanned");
}

int Explorer::CountChoice(const Vec2& goal_world) {
  for (auto& [at, count] : s_.goals_chosen)
    if ((at - goal_world).norm() <= options_.nbv2d.visited_radius_m) return ++count;
  s_.goals_chosen.emplace_back(goal_world, 1);
  return 1;
}

Decision Explorer::Decide(int scan_id, StageTimes times, const std::string& note,
                          bool after_scan) {
  StageTimer timer(&times);
  s_.last_goal_2d = false;
  Decision d;
  d.scan_id = scan_id;
  d.mode = options_.explore.mode;
  d.note = note;
  d.jump_edges = s_.ep.JumpEdges();
  d.explored_area_m2 = s_.ep.AreaM2();
  if (s_.grid.width() == 0) {
    // Nothing seen yet (an empty first scan, a refused one): that is no reason to end the
    // exploration. Stay and scan again.
    d.kind = Decision::Kind::kGoal;
    d.planner = Decision::Planner::k2d;
    d.goal = Pose2{s_.robot_xy.x(), s_.robot_xy.y(), 0.0};
    d.note += "nothing explored yet: scan again";
    d.times_ms = std::move(times);
    return d;
  }
  const DistanceField distances(s_.grid, s_.robot_xy, options_.plan);
  timer.Lap("plan");

  if (mode_->Decide3d(stages_, distances, &s_, &d, &times)) {
    d.times_ms = std::move(times);
    return d;
  }
  timer.Restart();

  // 2D (section 2): jump edges inside explored rooms are not frontiers any more (the 3D
  // stage has covered the room); the edge must lie well inside, not on its doorway.
  // (A room's box first: the ring test over every room per edge grew with the building.)
  auto inside_done_room = [&](const JumpEdge& e) {
    const Vec2 mid = e.seg.mid();
    for (std::size_t r = 0; r < s_.rooms.size(); ++r) {
      const Room& room = s_.rooms[r];
      if (s_.progress[r].status != RoomProgress::Status::kDone ||
          (!room.bbox.isEmpty() && !room.bbox.contains(mid)))
        continue;
      if (InsideRingBy(room.polygon, mid, options_.grid.robot_radius_m)) return true;
    }
    return false;
  };
  std::vector<JumpEdge> edges;
  for (const JumpEdge& e : d.jump_edges)
    if (!inside_done_room(e)) edges.push_back(e);
  auto run_nbv2d = [&] {
    d.nbv2d = nbv2d_.Run(edges, s_.grid, distances, s_.visited, s_.Unreachable(), s_.Blocked(),
                         s_.no_gain);
    for (const Candidate& c : d.nbv2d.candidates)  // rays cast this time, and too few seen
      if (c.status == Candidate::Status::kNoGain && c.visible_unknown_m2 >= 0.0)
        s_.no_gain.push_back(c.position_world);
  };
  run_nbv2d();
  if (d.nbv2d.best < 0 && options_.nbv2d.unbacked_edge_m > 0.0) {
    // No frontier left among the jump edges: before the exploration may end, a wall line
    // that no return backs over a door's width is a frontier too.
    const std::size_t n_jump = edges.size();
    for (const JumpEdge& e :
         UnbackedRealEdges(s_.ep.BoundaryEdges(), s_.grid, options_.nbv2d.unbacked_edge_m,
                           options_.polygon.jump_chain_turn_deg * M_PI / 180.0))
      if (!inside_done_room(e)) edges.push_back(e);
    if (edges.size() > n_jump) {
      run_nbv2d();
      if (d.nbv2d.best >= 0)
        d.note += std::to_string(edges.size() - n_jump) +
                  " stretches of wall line no return backs taken as frontiers; ";
    }
  }
  const ExploreOptions& xo = options_.explore;
  if (after_scan && xo.stall_scans > 0 && s_.stall_scans >= xo.stall_scans &&
      d.explored_area_m2 - s_.stall_start_area_m2 < xo.stall_min_area_m2) {
    // A stall: the last scans on 2D goals added (almost) nothing. The frontiers left are
    // given up, by name, rather than visited forever.
    char why[160];
    std::snprintf(why, sizeof(why), "stall: %d scans on 2D goals added %.2f m^2", s_.stall_scans,
                  d.explored_area_m2 - s_.stall_start_area_m2);
    for (Candidate& c : d.nbv2d.candidates)
      if (c.status == Candidate::Status::kOk) {
        s_.GiveUp(c.position_world, scan_id, why);
        c.status = Candidate::Status::kUnreachable;
      }
    d.nbv2d.best = -1;
    d.note += std::string(why) + ": the frontiers left are given up; ";
    s_.stall_scans = 0;
  }
  // The loop guard: a spot chosen again and again without a scan there is given up.
  for (int guard = 0; after_scan && d.nbv2d.best >= 0 && guard < 1000; ++guard) {
    const Vec2 g = d.nbv2d.candidates[d.nbv2d.best].position_world;
    const int times_chosen = CountChoice(g);
    if (times_chosen <= xo.max_goal_repeats) break;
    s_.GiveUp(g, scan_id,
              "loop: chosen " + std::to_string(times_chosen) + " times, never scanned there");
    d.note += "goal given up after " + std::to_string(times_chosen - 1) + " visits short of it; ";
    run_nbv2d();
  }
  timer.Lap("nbv2d");
  for (const Candidate& c : d.nbv2d.candidates)
    d.open_jump_edges +=
        c.status != Candidate::Status::kClosed && c.status != Candidate::Status::kNoGain;
  d.planner = Decision::Planner::k2d;
  d.kind = Decision::Kind::kExplorationDone;
  if (d.nbv2d.best >= 0) {
    d.kind = Decision::Kind::kGoal;
    const Vec2 g = d.nbv2d.candidates[d.nbv2d.best].position_world;
    d.goal = Pose2{g.x(), g.y(), std::atan2(g.y() - s_.robot_xy.y(), g.x() - s_.robot_xy.x())};
  } else {
    mode_->DecideWithoutFrontier(stages_, distances, &s_, &d);
    timer.Lap("final");  // the final pass over the grid, growing rooms, entering them
  }
  s_.last_goal_2d = d.kind == Decision::Kind::kGoal && d.planner == Decision::Planner::k2d;
  d.times_ms = std::move(times);
  return d;
}

}  // namespace roomex

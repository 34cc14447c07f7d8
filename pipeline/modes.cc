#include "pipeline/modes.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <memory>

#include "pipeline/explorer.h"
#include "stages/ring.h"

namespace roomex {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
      .count();
}

// Traces one scan into the model in memory and clears the robot's own body (it stood
// there: that space is free even where no beam looked).
void IntegrateIntoModel(const PipelineOptions& o, const Scan& scan, ExplorerState* s) {
  if (!s->model) return;
  s->model->Integrate(scan, o.sensor.AngularStepRad());
  s->model->ClearCylinder(scan.T_world_sensor.translation().head<2>(), o.body.radius_m,
                          o.body.floor_clearance_m, o.body.height_m);
  s->peak_voxel_bytes = std::max(s->peak_voxel_bytes, s->model->MemoryBytes());
}

// A 3D goal at the best candidate of `nbv3d`.
void Goal3d(const Nbv3dResult& nbv3d, Decision* d) {
  const Candidate3d& best = nbv3d.candidates[nbv3d.best];
  d->kind = Decision::Kind::kGoal;
  d->planner = Decision::Planner::k3d;
  d->goal = Pose2{best.sensor_world.x(), best.sensor_world.y(), best.yaw_rad};
}

// A key of a loop's vertices (to the millimetre) that does not depend on where the walk
// that closed it started.
std::uint64_t LoopKey(const Ring2& loop) {
  std::uint64_t sum = loop.size();
  for (const Vec2& v : loop) {
    std::uint64_t h = static_cast<std::uint64_t>(CellKey(std::llround(std::clamp(v.x(), -1e6, 1e6) * 1e3),
                                                         std::llround(std::clamp(v.y(), -1e6, 1e6) * 1e3)));
    h ^= h >> 33;  // splitmix64's finaliser: every bit of the key moves every bit here
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ULL;
    h ^= h >> 33;
    sum += h;
  }
  return sum;
}

// Is at least min_fraction of `loop` inside EP? By EP's intersection where it matters; but
// a loop turned down before is not asked again until EP has grown by what it lacked (its
// explored part cannot grow faster), and the grid's explored cells (EP rasterised, to
// within half a cell along both outlines) decide a loop clearly short, or clearly not
// short (by a cell's width along the loop), at a small part of the intersection's cost.
bool EnoughExploredInside(const Ring2& loop, double min_fraction, ExplorerState* s) {
  const double need_m2 = min_fraction * std::abs(SignedArea(loop));
  const double ep_m2 = s->ep.AreaM2();
  const std::uint64_t key = LoopKey(loop);
  auto& short_of = s->loops_short_of_explored;
  if (const auto it = short_of.find(key); it != short_of.end()) {
    const auto [explored_m2, ep_then_m2] = it->second;
    if (explored_m2 + (ep_m2 - ep_then_m2) < need_m2) return false;
  }
  auto remember_short = [&](double explored_m2) {
    if (short_of.size() >= ExplorerState::kMaxLoopsRemembered) short_of.clear();
    short_of[key] = {explored_m2, ep_m2};
    return false;
  };
  double perimeter_m = 0.0;
  for (std::size_t i = 0; i < loop.size(); ++i)
    perimeter_m += (loop[(i + 1) % loop.size()] - loop[i]).norm();
  const double raster_m2 = s->grid.ExploredAreaInsideM2(loop);
  const double margin_m2 = perimeter_m * s->grid.resolution_m();
  if (raster_m2 + margin_m2 < need_m2) return remember_short(raster_m2 + margin_m2);
  // Clearly enough on the raster too: CGAL's intersection (tens of ms on a ragged EP)
  // is asked only where the two bounds straddle the need.
  if (raster_m2 - margin_m2 >= need_m2) return true;
  const double explored_m2 = s->ep.IntersectionAreaM2(loop);
  return explored_m2 >= need_m2 || remember_short(explored_m2);
}

class TwoDMode : public ModePolicy {};

class RoomsMode : public ModePolicy {
 public:
  // Section 3: the high band's real edges join A, then Algorithm 1 looks for rooms not
  // yet known. A loop is a room only where the robot has seen free space: this rejects
  // loops around the inside of a thick wall.
  bool DetectRooms(const ModeStages& st, const SliceResult& slice, int scan_id,
                   ExplorerState* s, std::vector<Room>* found) const override {
    for (const LineSegment& l : st.vectorize.Run(slice.room_band).lines) s->walls.Add(l.seg);
    std::vector<Vec2> wall_points;
    for (int k = 0; k < slice.room_band.size(); ++k)
      if (slice.room_band.Valid(k)) wall_points.push_back(slice.room_band.PointWorld(k));
    s->grid.MarkWalls(wall_points);
    // Nothing new to close a room with: no line of A changed and EP grew by less than a
    // square decimetre (a 3D view inside a known room): Algorithm 1 would answer as
    // before, and no region of the grid can have closed (the grid's window moves with
    // the robot, so a region it cut may now fit: the next change or the final pass
    // finds it).
    const double area_m2 = s->ep.AreaM2();
    if (s->walls.revision() == s->rooms_walls_revision &&
        std::abs(area_m2 - s->rooms_area_m2) < 0.01)
      return true;
    s->rooms_walls_revision = s->walls.revision();
    s->rooms_area_m2 = area_m2;
    const double min_fraction = st.options.rooms.min_explored_fraction;
    // Nor where the grid sees more than one room inside the loop (one closed across an
    // aisle narrower than λ): the grid detector finds those rooms.
    const bool check_loops = st.options.grid_rooms.check_wall_loops;
    auto explored_inside = [s, min_fraction, check_loops, &st](const Ring2& loop) {
      return EnoughExploredInside(loop, min_fraction, s) &&
             (!check_loops ||
              st.grid_room_detector.RoomsInside(s->grid, loop, &s->rooms_inside) <= 1);
    };
    Room room;
    while (st.room_detector.DetectNear(s->walls.lines(), s->rooms, s->robot_xy, &room,
                                       explored_inside)) {
      room.id = static_cast<int>(s->rooms.size());
      room.detected_at_scan = scan_id;
      s->rooms.push_back(room);
      s->progress.emplace_back();
      found->push_back(room);
    }
    // Where Algorithm 1 cannot close a room: closed regions of the explored grid.
    for (Room& r : st.grid_room_detector.Run(s->grid, s->rooms, /*closed_only=*/true,
                                             st.grid_room_detector.WindowAround(s->robot_xy)))
      Add(std::move(r), scan_id, s, found);
    return true;
  }

  // Section 4: the active room's model takes every scan taken in it; a room waiting for
  // the robot becomes active when a scan is taken inside it.
  bool IntegrateVoxels(const ModeStages& st, const Scan& scan, ExplorerState* s) const override {
    if (!st.options.explore.rooms_in_3d) return false;
    if (s->active_room >= 0) {
      IntegrateIntoModel(st.options, scan, s);
      return true;
    }
    for (std::size_t r = 0; r < s->rooms.size(); ++r)
      if (s->progress[r].status == RoomProgress::Status::kPending &&
          PointInRing(s->rooms[r].polygon, s->robot_xy)) {
        Activate(st.options, static_cast<int>(r), s);
        break;
      }
    return true;
  }

  std::string TakeNote() const {
    std::string n;
    n.swap(note_);
    return n;
  }

  bool Decide3d(const ModeStages& st, const DistanceField& distances, ExplorerState* s,
                Decision* d, StageTimes* times) const override {
    if (!s->model || s->active_room < 0) return false;
    const auto t0 = std::chrono::steady_clock::now();
    d->nbv3d = st.nbv3d.Run(*s->model, distances, s->Spent());
    d->has_nbv3d = true;
    d->room = s->active_room;
    (*times)["nbv3d"] = MsSince(t0);
    RoomProgress& p = s->progress[s->active_room];
    const bool over_limit = p.scans_3d >= st.options.explore.max_scans_per_room;
    if (!d->nbv3d.room_done && !over_limit) {
      Goal3d(d->nbv3d, d);
      s->pending_3d_goal = true;
      return true;
    }
    Close(over_limit ? RoomProgress::ClosedBecause::kScanLimit
                     : ClosedBecauseOf(d->nbv3d.outcome),
          d, s);
    return false;  // the 2D planner leaves the room
  }

  // No frontier left: the final pass gives every explored region not yet in a room its
  // room; then go into a detected room the robot has not entered yet.
  bool DecideWithoutFrontier(const ModeStages& st, const DistanceField& distances,
                             ExplorerState* s, Decision* d) const override {
    // (After a 3D view inside a known room neither A nor EP changed: nothing new to find.)
    // The pass reads the whole grid: while rooms still wait for their 3D phase, it runs
    // again only once EP has changed by a room's least area since it last ran. A room it
    // would find sooner is found once no room is left waiting, so the exploration never
    // ends without a pass over its final map.
    const double area_m2 = s->ep.AreaM2();
    const bool changed = s->walls.revision() != s->final_walls_revision ||
                         std::abs(area_m2 - s->final_area_m2) >= 0.01;
    bool rooms_waiting = false;
    if (st.options.explore.rooms_in_3d)
      for (std::size_t r = 0; r < s->rooms.size() && !rooms_waiting; ++r)
        rooms_waiting = s->progress[r].status == RoomProgress::Status::kPending &&
                        s->progress[r].entry_attempts < st.options.room_entry.max_attempts;
    const bool deferred = changed && rooms_waiting &&
                          std::abs(area_m2 - s->final_area_m2) < st.grid_room_detector.MinAreaM2();
    if (changed && !deferred) FinalPass(st, s, d);
    GrowNewRooms(st, s, d);
    if (st.options.explore.rooms_in_3d) {
      if (EnterNearestWaitingRoom(st, distances, s, d)) return true;
      // No waiting room could be entered after all: the deferred pass runs now.
      if (deferred) {
        FinalPass(st, s, d);
        GrowNewRooms(st, s, d);
        if (EnterNearestWaitingRoom(st, distances, s, d)) return true;
      }
    }
    MergeRoomsFoundInPieces(st, s, d);  // the exploration ends here: its rooms are final
    return false;
  }

 private:
  // The final pass over the whole grid: every explored region not yet in a room, and
  // then the room-sized stretches those regions left out, become rooms.
  void FinalPass(const ModeStages& st, ExplorerState* s, Decision* d) const {
    s->final_walls_revision = s->walls.revision();
    s->final_area_m2 = s->ep.AreaM2();
    for (Room& r : st.grid_room_detector.Run(s->grid, s->rooms, /*closed_only=*/false))
      Add(std::move(r), d->scan_id, s, &d->new_rooms);
    // Then the stretches of explored space those regions left out (each was mostly a
    // known room's) that are a room's size and a door's width.
    for (Room& r : st.grid_room_detector.LeftoverRooms(s->grid, s->rooms))
      Add(std::move(r), d->scan_id, s, &d->new_rooms);
  }
  // The map is complete and every room has had its 3D phase: the stretches of one
  // corridor, announced one by one as the robot went, become one room under the lowest
  // id; the others keep their record and name the room they joined.
  // (A recorded sequence may go on after a decision without frontiers: the merge runs
  // again only once the map has changed.)
  void MergeRoomsFoundInPieces(const ModeStages& st, ExplorerState* s, Decision* d) const {
    const double area_m2 = s->ep.AreaM2();
    if (s->walls.revision() == s->merge_walls_revision &&
        std::abs(area_m2 - s->merge_area_m2) < 0.01)
      return;
    s->merge_walls_revision = s->walls.revision();
    s->merge_area_m2 = area_m2;
    for (const RoomMerge& m : st.grid_room_detector.CorridorStretches(s->grid, s->rooms)) {
      Room& keeper = s->rooms[static_cast<std::size_t>(m.rooms.front())];
      std::string merged;
      for (std::size_t i = 1; i < m.rooms.size(); ++i) {
        Room& r = s->rooms[static_cast<std::size_t>(m.rooms[i])];
        r.merged_into = keeper.id;
        merged += (i > 1 ? ", " : "") + std::to_string(r.id);
        // Rooms merged into it before now belong to the keeper (no chains).
        for (Room& earlier : s->rooms)
          if (earlier.merged_into == r.id) earlier.merged_into = keeper.id;
      }
      SetRoomPolygon(m.polygon, m.area_m2, &keeper);
      char why[160];
      std::snprintf(why, sizeof(why),
                    " merged into room %d (stretches of one corridor, open to each other over "
                    "%.1f m or more; now %.1f m^2); ",
                    keeper.id, m.opening_m, m.area_m2);
      d->note += (m.rooms.size() > 2 ? "rooms " : "room ") + merged + why;
    }
  }
  // The map is complete: each room not grown yet takes in the furniture inside it
  // (online, its neighbours' unexplored space could not be told from furniture, and a
  // grown room would change what Algorithm 1 closes next).
  void GrowNewRooms(const ModeStages& st, ExplorerState* s, Decision* d) const {
    for (; s->rooms_grown < s->rooms.size(); ++s->rooms_grown) {
      Room& room = s->rooms[s->rooms_grown];
      std::vector<Room> others = s->rooms;
      others.erase(others.begin() + static_cast<long>(s->rooms_grown));
      const double before_m2 = room.area_m2;
      st.grid_room_detector.GrowOverFurniture(s->grid, others, &room);
      if (room.area_m2 > before_m2 + 0.05) {
        char grew[96];
        std::snprintf(grew, sizeof(grew), "room %d grown over its furniture by %.1f m^2; ", room.id,
                      room.area_m2 - before_m2);
        d->note += grew;
      }
    }
  }
  // Sends the robot into the waiting room nearest to it; rooms it cannot enter are
  // closed as such. False when no room is left to enter.
  bool EnterNearestWaitingRoom(const ModeStages& st, const DistanceField& distances,
                               ExplorerState* s, Decision* d) const {
    // The waiting rooms nearest to the robot first (by their boxes; ties by id): the
    // distance field then settles only as far as the room it sends the robot to, and the
    // robot does not cross the building for one room while another waits next to it.
    std::vector<std::pair<double, std::size_t>> waiting;
    for (std::size_t r = 0; r < s->rooms.size(); ++r)
      if (s->progress[r].status == RoomProgress::Status::kPending)
        waiting.emplace_back(s->rooms[r].bbox.isEmpty()
                                 ? 0.0
                                 : s->rooms[r].bbox.exteriorDistance(s->robot_xy),
                             r);
    std::sort(waiting.begin(), waiting.end());
    // Each room's spots are looked up in a field that settles towards that room, one
    // field retargeted room by room: the way to a far room costs about its corridor, not
    // the whole disc out to it (the distances are the same). Unless the decision's own
    // field has settled the whole map already.
    std::unique_ptr<DistanceField> toward;
    for (const auto& [box_distance_m, r] : waiting) {
      const bool tried_enough =
          s->progress[r].entry_attempts >= st.options.room_entry.max_attempts;
      const DistanceField* field = &distances;
      if (!tried_enough && !distances.exhausted()) {
        if (!toward)
          toward = std::make_unique<DistanceField>(s->grid, s->robot_xy, st.options.plan,
                                                   s->rooms[r].bbox);
        else
          toward->Retarget(s->rooms[r].bbox);
        field = toward.get();
      }
      const std::optional<Vec2> spot =
          tried_enough ? std::nullopt
                       : st.room_entry.Run(s->rooms[r], s->grid, *field, s->Unreachable());
      if (!spot) {
        s->progress[r].status = RoomProgress::Status::kUnreachable;
        s->progress[r].closed_because = RoomProgress::ClosedBecause::kCannotEnter;
        d->note += "room " + std::to_string(r) + " cannot be entered; ";
        continue;
      }
      ++s->progress[r].entry_attempts;
      d->kind = Decision::Kind::kGoal;
      d->goal = Pose2{spot->x(), spot->y(),
                      std::atan2(spot->y() - s->robot_xy.y(), spot->x() - s->robot_xy.x())};
      d->note += "entering room " + std::to_string(r) + " for its 3D phase; ";
      return true;
    }
    return false;
  }
  static void Add(Room room, int scan_id, ExplorerState* s, std::vector<Room>* found) {
    room.id = static_cast<int>(s->rooms.size());
    room.detected_at_scan = scan_id;
    s->rooms.push_back(room);
    s->progress.emplace_back();
    found->push_back(std::move(room));
  }
  mutable std::string note_;  // what the last step could not do, for the decision's note
  // The room's model over its cuboid; every stored scan taken inside builds it.
  void Activate(const PipelineOptions& o, int r, ExplorerState* s) const {
    const Room& room = s->rooms[r];
    Eigen::AlignedBox3d box = room.cuboid;
    box.min().head<2>().array() -= o.voxel.xy_margin_m;
    box.max().head<2>().array() += o.voxel.xy_margin_m;
    box.min().z() = 0.0;
    box.max().z() = o.rooms.wall_height_m + o.voxel.ceiling_margin_m;
    try {
      s->model = std::make_unique<VoxelModel>(o.voxel, box, room.polygon, true);
    } catch (const std::length_error& e) {
      // A room too large for one model at this voxel size gets no 3D phase (and says so)
      // rather than taking the machine's memory.
      s->progress[r].status = RoomProgress::Status::kDone;
      s->progress[r].closed_because = RoomProgress::ClosedBecause::kModelTooLarge;
      note_ += "room " + std::to_string(r) + ": " + e.what() + "; ";
      return;
    }
    s->active_room = r;
    RoomProgress& p = s->progress[r];
    p.status = RoomProgress::Status::kActive;
    for (int i : s->store.InsideRing(room.polygon)) {
      IntegrateIntoModel(o, s->store.Get(i), s);
      ++p.scans_integrated;
    }
    p.unseen_at_start = s->model->CountInFootprint().unseen;
  }

  static void Close(RoomProgress::ClosedBecause why, Decision* d, ExplorerState* s) {
    RoomProgress& p = s->progress[s->active_room];
    const Nbv3dResult& last = d->nbv3d;
    p.status = RoomProgress::Status::kDone;
    p.unseen_at_end = last.unseen;
    p.potential_seen_at_end = last.potential_seen;
    p.best_visible_at_end = last.best_visible;
    p.undersampled_at_end = last.undersampled;
    p.surface_at_end = last.surface;
    p.model_bytes = s->model->MemoryBytes();
    p.scans_integrated = s->model->scans_integrated();
    p.closed_because = why;
    if (s->on_room_done) s->on_room_done(s->rooms[s->active_room], *s->model, last);
    d->rooms_done.push_back(s->active_room);
    s->model.reset();  // only the current room's model is ever in memory
    s->active_room = -1;
  }
};

class Global3dMode : public ModePolicy {
 private:
  mutable std::string note_;

 public:
  bool IntegrateVoxels(const ModeStages& st, const Scan& scan, ExplorerState* s) const override {
    const Eigen::AlignedBox3d bounds = ExploredBoundsOf(*s, st.options);
    try {
      if (!s->model)
        s->model = std::make_unique<VoxelModel>(st.options.voxel, bounds, Ring2{}, false);
      s->model->Grow(bounds);
    } catch (const std::length_error& e) {
      // The one model of everything is over its budget: it keeps the extent it has.
      note_ += std::string(e.what()) + "; the global model stops growing; ";
    }
    IntegrateIntoModel(st.options, scan, s);
    return true;
  }

  std::string TakeNote() const {
    std::string n;
    n.swap(note_);
    return n;
  }

  bool Decide3d(const ModeStages& st, const DistanceField& distances, ExplorerState* s,
                Decision* d, StageTimes* times) const override {
    if (!s->model) return false;
    const auto t0 = std::chrono::steady_clock::now();
    d->nbv3d = st.nbv3d.Run(*s->model, distances, s->Spent());
    d->has_nbv3d = true;
    d->room = -1;
    (*times)["nbv3d"] = MsSince(t0);
    if (d->nbv3d.room_done) d->kind = Decision::Kind::kExplorationDone;
    else Goal3d(d->nbv3d, d);
    return true;
  }
};

}  // namespace

std::unique_ptr<ModePolicy> MakeModePolicy(ExploreMode mode) {
  switch (mode) {
    case ExploreMode::k2d: return std::make_unique<TwoDMode>();
    case ExploreMode::kRooms: return std::make_unique<RoomsMode>();
    case ExploreMode::kGlobal3d: return std::make_unique<Global3dMode>();
  }
  return std::make_unique<TwoDMode>();
}

}  // namespace roomex

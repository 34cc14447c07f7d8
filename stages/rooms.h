// Room detection (paper section 3, Algorithm 1): closed loops of real wall edges from the
// high band, adjacent when their nearest endpoints are closer than the doorway length.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "stages/types.h"

namespace roomex {

struct RoomsOptions {
  double doorway_m = 1.0;        // λ: lines whose nearest ends are closer are adjacent
  double min_area_m2 = 4.0;      // A_min: smaller loops (corners of a room) are no room
  double wall_height_m = 2.6;    // the cuboid's height for the 3D stage
  double min_line_m = 0.3;       // shorter lines are ignored (clutter)
  double max_known_overlap = 0.5;  // a loop covering more of a known room is not new
  double max_turn_deg = 150.0;   // the walk never turns back sharper than this
  double max_outside_m = 0.06;   // next line may start this far behind the current wall
  double join_m = 0.35;          // ends closer than this touch (corner or T-junction)
  double split_m = 0.35;         // a line ending this close to another's middle splits it
  double min_explored_fraction = 0.5;  // of a room's area inside the exploration polygon
  // Online, Algorithm 1 looks at the lines and known rooms within this distance of the
  // robot (in x and in y), so that its cost does not grow with the building; larger
  // rooms are left to the grid detector. 0 = all of A.
  double window_m = 15.0;
  // A gap wider than λ between the facing ends of two collinear wall lines (the shorter
  // one's ends within 0.1 m of the longer one's line) and no wider than this
  // is a doorway too: a double door, or a wall stretch hidden behind furniture; an
  // opening wider than that (an open-front cubicle) stays open. The walk
  // may cross it. 0 = off: only λ joins lines (the paper). configs/ipa_floorplans.yaml
  // sets 1.8 m (two 0.9 m leaves).
  double collinear_door_m = 0.0;
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("doorway_m", doorway_m);
    v("min_area_m2", min_area_m2);
    v("wall_height_m", wall_height_m);
    v("min_line_m", min_line_m);
    v("max_known_overlap", max_known_overlap);
    v("max_turn_deg", max_turn_deg);
    v("max_outside_m", max_outside_m);
    v("join_m", join_m);
    v("split_m", split_m);
    v("min_explored_fraction", min_explored_fraction);
    v("window_m", window_m);
    v("collinear_door_m", collinear_door_m);
  }
  void Validate() const;
};

struct Room {
  // Which detector found it: Algorithm 1's closed loop of wall lines, a closed region of
  // the explored grid (stages/grid_rooms.h) online, or a region of the final pass.
  enum class Source { kWallLoop, kGridClosed, kGridFinal };
  int id = -1;
  Source source = Source::kWallLoop;
  Ring2 polygon;                 // vertices in order (counter-clockwise)
  double area_m2 = 0.0;
  Eigen::AlignedBox2d bbox;      // of the polygon
  Eigen::AlignedBox3d cuboid;    // bbox x [0, wall height]: the voxel model's extent
  std::vector<int> lines;        // indices into the A it was found in, in loop order
  int detected_at_scan = -1;
  // At the end of the exploration, a room found in pieces (a corridor announced stretch
  // by stretch) is merged into its piece of lowest id, whose polygon then covers them
  // all; the others keep their record and name it here. -1: a room of its own.
  int merged_into = -1;
};

// Sets a room's polygon, area, box and its cuboid's footprint (the cuboid's height stays).
void SetRoomPolygon(const Ring2& ring, double area_m2, Room* room);
// How many of `rooms` are rooms of their own (not merged into another).
std::size_t CountRoomsOfTheirOwn(const std::vector<Room>& rooms);

class RoomDetector {
 public:
  explicit RoomDetector(const RoomsOptions& options);
  // Algorithm 1 over the set A of real edges: the first enclosed loop, starting from
  // each line in turn, whose area exceeds A_min and that is not a known room. The order
  // of A does not matter: lines are taken in a canonical order. Lines are split where
  // another line ends against their middle; pieces on a known room's boundary are not
  // used again. Returns false if none.
  // `accept`, if given, can veto a closed loop (e.g. one around the inside of a thick
  // wall, where nothing was ever explored); a vetoed loop is treated like one too small.
  using LoopFilter = std::function<bool(const Ring2& polygon)>;
  bool Detect(const std::vector<Segment2>& A, const std::vector<Room>& known, Room* room,
              const LoopFilter& accept = nullptr) const;
  // Detect on the lines of A and the known rooms whose boxes reach within window_m of
  // `center_world` (the robot). Room::lines index into A as with Detect.
  bool DetectNear(const std::vector<Segment2>& A, const std::vector<Room>& known,
                  const Vec2& center_world, Room* room, const LoopFilter& accept = nullptr) const;
  // Detect repeatedly until no new room is found (offline use and tests).
  std::vector<Room> DetectAll(const std::vector<Segment2>& A) const;

 private:
  // Appends a piece across every collinear door (RoomsOptions::collinear_door_m) with
  // piece_of -1.
  void AddCollinearDoors(std::vector<Segment2>* pieces, std::vector<int>* piece_of) const;

  RoomsOptions options_;
};

const char* ToString(Room::Source s);  // "wall_loop", "grid_closed", "grid_final"

// The set A of the paper: every real high-band wall edge seen so far, in the world frame.
// The same wall seen from several scans is kept once: a new line that lies on an existing
// one (parallel within 3 degrees, both ends within `tolerance_m` of its line, no gap wider
// than `max_gap_m` between them) extends it. Indices never change, so a Room's `lines`
// stay valid as A grows.
class WallMap {
 public:
  explicit WallMap(double tolerance_m = 0.05, double max_gap_m = 0.2)
      : tolerance_m_(tolerance_m), max_gap_m_(max_gap_m) {}
  void Add(const Segment2& line);
  const std::vector<Segment2>& lines() const { return lines_; }
  std::size_t MemoryBytes() const { return lines_.capacity() * sizeof(Segment2); }
  // Counts the changes of A (a line added, or grown by more than tolerance_m): equal
  // revisions, A as it was to within the tolerance.
  std::size_t revision() const { return revision_; }

 private:
  double tolerance_m_;
  double max_gap_m_;
  std::vector<Segment2> lines_;
  std::size_t revision_ = 0;
};

// Area of the intersection of two simple polygons (exact booleans), in m^2.
double IntersectionAreaM2(const Ring2& a, const Ring2& b);

}  // namespace roomex

// Room detection (paper section 3, Algorithm 1): closed loops of real wall edges from the
// high band, adjacent when their nearest endpoints are closer than the doorway length.
#pragma once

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
  void Validate() const;
};

struct Room {
  int id = -1;
  Ring2 polygon;                 // vertices in order (counter-clockwise)
  double area_m2 = 0.0;
  Eigen::AlignedBox2d bbox;      // of the polygon
  Eigen::AlignedBox3d cuboid;    // bbox x [0, wall height]: the voxel model's extent
  std::vector<int> lines;        // indices into the A it was found in, in loop order
  int detected_at_scan = -1;
};

class RoomDetector {
 public:
  explicit RoomDetector(const RoomsOptions& options);
  // Algorithm 1 over the set A of real edges: the first enclosed loop, starting from
  // each line in turn, whose area exceeds A_min and that is not a known room. The order
  // of A does not matter: lines are taken in a canonical order. Lines of `known` rooms
  // (indices into the same A) are not used again. Returns false if none.
  bool Detect(const std::vector<Segment2>& A, const std::vector<Room>& known, Room* room) const;
  // Detect repeatedly until no new room is found (offline use and tests).
  std::vector<Room> DetectAll(const std::vector<Segment2>& A) const;

 private:
  RoomsOptions options_;
};

// Area of the intersection of two simple polygons (exact booleans), in m^2.
double IntersectionAreaM2(const Ring2& a, const Ring2& b);

}  // namespace roomex

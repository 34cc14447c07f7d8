// Polygon (paper section 2): the measurement polygon P_i of one scan and the
// exploration polygon EP_i = EP_{i-1} ∪ P_i, with its jump edges.
// The union runs on CGAL's exact kernel; CGAL stays inside polygon.cc.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "stages/slice.h"
#include "stages/types.h"
#include "stages/vectorize.h"

namespace roomex {

enum class EdgeKind : std::uint8_t { kReal, kJump };

// P_i: a simple counter-clockwise polygon; edge i runs from vertices[i] to vertices[i+1].
struct MeasurementPolygon {
  Ring2 vertices;
  std::vector<EdgeKind> kinds;  // one per edge
  Vec2 origin_world = Vec2::Zero();
  std::vector<Segment2> RealEdges() const;
  std::vector<Segment2> JumpEdges() const;
};

struct PolygonOptions {
  double corner_join_m = 0.15;       // gap between segment ends closed as a real corner
  bool keep_unsegmented_points = true;  // see README: never claim space behind a return
  double min_jump_edge_m = 0.6;      // Δr: shorter jump edges of EP are dropped
  // Jump edges shorter than Δr that meet end to start are one jump edge where the
  // direction turns by at most this there (the halves of a door seen from two places meet
  // in a shallow V, neither Δr long); 0 joins only collinear pieces, as the paper does.
  double jump_chain_turn_deg = 60.0;
  double min_area_m2 = 1e-4;         // smaller polygons are degenerate
  // EP is kept as pieces cut along a square grid of this side, so that adding P_i costs
  // what P_i touches, not what the building holds; 0 keeps EP in one piece. The jump
  // edges, area and boundary are those of the whole EP either way.
  double tile_m = 8.0;
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("corner_join_m", corner_join_m);
    v("keep_unsegmented_points", keep_unsegmented_points);
    v("min_jump_edge_m", min_jump_edge_m);
    v("jump_chain_turn_deg", jump_chain_turn_deg);
    v("min_area_m2", min_area_m2);
    v("tile_m", tile_m);
  }
  void Validate() const;
};

// Result of checking a ring before it is given to CGAL.
struct RingCheck {
  enum class Problem { kNone, kTooFewVertices, kNonFinite, kZeroArea, kSelfIntersecting,
                       kRepeatedVertex };
  Problem problem = Problem::kNone;
  std::string message;               // names the problem and where it is
  bool ok() const { return problem == Problem::kNone; }
};

// Simple, finite, non-zero area, no repeated vertex. Orientation is not checked here.
RingCheck CheckRing(const Ring2& ring, double min_area_m2);
double SignedArea(const Ring2& ring);

// Builds P_i from a profile and its segments. Segments replace the returns they cover;
// other returns stay as vertices (keep_unsegmented_points) and every edge that is not
// part of a segment or a corner is a jump edge.
MeasurementPolygon BuildMeasurementPolygon(const RangeProfile& profile, const Segments& segs,
                                           const PolygonOptions& options);

struct JumpEdge {
  Segment2 seg;        // directed so that the explored side is on the left
  double length_m() const { return seg.length(); }
};

class ExplorationPolygon {
 public:
  explicit ExplorationPolygon(const PolygonOptions& options);
  ~ExplorationPolygon();
  ExplorationPolygon(ExplorationPolygon&&) noexcept;
  ExplorationPolygon& operator=(ExplorationPolygon&&) noexcept;

  // EP <- EP ∪ P. Refuses (kInvalidInput, with `error`) a polygon that fails CheckRing,
  // lies farther than 10^6 m from the origin or spans more than 4,096 tiles; EP is then
  // unchanged.
  StageStatus Add(const MeasurementPolygon& p, std::string* error = nullptr);
  // Union with a plain region whose edges are all real (tests, fixtures).
  bool empty() const;
  double AreaM2() const;
  // EP's regions, cut along the tile grid (tile_m): pieces that share tile edges. Drawn
  // with a nonzero fill they show EP; its boundary is BoundaryEdges().
  std::vector<PolygonWithHoles2> Regions() const;
  // Jump edges of EP at least min_jump_edge_m long (collinear pieces merged).
  std::vector<JumpEdge> JumpEdges() const;
  // Every boundary edge of EP with its kind (for figures).
  std::vector<std::pair<Segment2, EdgeKind>> BoundaryEdges() const;
  bool Contains(const Vec2& p) const;
  // Area of EP ∩ ring (the ring must pass CheckRing; 0 otherwise).
  double IntersectionAreaM2(const Ring2& ring) const;
  int num_real_edges() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Chains pieces of a boundary where one ends exactly where another starts and the
// direction turns by at most max_turn_rad there (greedily: each piece takes the
// straightest piece starting at its end, and a piece claimed by two goes to the straighter
// claim); a chain ends where its direction has turned by more than max_turn_rad from its
// first piece's. Each chain comes back as its chord, from its first piece's start to its
// last piece's end, if that chord is at least min_chord_m long. Chains start at pieces
// nothing runs into, then (closed loops, the rest of a chain that turned too far) at the
// first piece left.
std::vector<Segment2> ChainedChords(const std::vector<Segment2>& pieces, double max_turn_rad,
                                    double min_chord_m);

// Pieces at least min_chord_m long stay as they are; the shorter ones are chained across
// turns of up to max_turn_rad (ChainedChords), so that what counts on its own is kept
// as it is and only the pieces too short to count are joined.
std::vector<Segment2> LongPiecesAndChainedShortOnes(const std::vector<Segment2>& pieces,
                                                    double max_turn_rad, double min_chord_m);

}  // namespace roomex

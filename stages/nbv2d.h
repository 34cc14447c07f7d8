// Next best view in 2D (paper section 2, eq. 3): one candidate per jump edge, at
// distance l in front of its midpoint on the explored side; the criterion
// I_j = k1 / d_j + k2 * sum_i alpha_ij picks the goal.
#pragma once

#include <string>
#include <vector>

#include "stages/grid.h"
#include "stages/plan.h"
#include "stages/polygon.h"

namespace roomex {

struct Nbv2dOptions {
  double candidate_distance_m = 0.6;  // l: in front of the jump edge midpoint
  double search_step_m = 0.1;         // step when the first spot is blocked
  double search_max_m = 1.2;          // give up beyond l + this
  double k1 = 0.0;                    // weight of 1/d_j; 0 = the sensor's max range
  double k2 = 0.0;                    // weight of sum alpha; 0 = 1/N
  double visited_radius_m = 0.4;      // a candidate this close to a past scan is spent
  double min_path_m = 0.05;           // d_j floor, so that 1/d_j stays finite
  // A jump edge is a frontier only if unknown space lies behind it: probed this far
  // beyond the edge, at least min_open_fraction of the samples must be neither explored
  // nor occupied. Jump edges that only skirt a wall (say, between door-jamb returns at a
  // grazing angle) or separate two explored areas are closed.
  double closed_probe_m = 0.3;
  // When no spot in front of the edge can be reached (a thin wedge of explored space seen
  // through a door), the reachable cell nearest to it within this radius stands in.
  double fallback_radius_m = 4.0;
  // Failing that too (a wedge so thin that no spot in it sees its own edge, say a door
  // seen at a slant through a thick wall), the reachable spot nearest to the edge within
  // fallback_radius_m stands in, if it is nearer to the edge by at least this than every
  // past scan: a scan from there looks through the opening closer and more head-on.
  // Each such goal gains this much on the edge, so an edge draws few of them. 0 = off.
  double peek_gain_m = 0.2;
  // When no jump edge has a candidate, stretches of EP's real boundary at least this long
  // that no return backs (UnbackedRealEdges: a door seen at a grazing angle, claimed by
  // a wall line) are frontiers too, before the exploration may end. 0 = off.
  double unbacked_edge_m = 0.6;
  double min_open_fraction = 0.3;
  // A jump edge whose spot the robot could not reach (furniture seen late blocks it)
  // gets a spot elsewhere, away from the goals it could not reach, while at most this
  // many of those lie near the edge; past that a spot near one is spent. Goals the loop
  // and stall guards gave up are never passed over. 0 = spent at the first.
  int unreachable_retries = 2;
  // Path lengths are computed exactly up to this far (m of path); a candidate beyond
  // first scores with a lower bound of its path (so an upper bound of its score), and its
  // path is computed only if that bound would make it the best. The choice is the same
  // as with every path exact (unless a far edge's nearest spot is unreachable while one
  // farther in is not: that edge is bounded by the nearer spot); the cost is bounded by
  // the near part of the map unless a far candidate wins. 0 = every path exact.
  double exact_path_m = 20.0;
  // The chosen candidate must see at least this much unexplored area (VisibleUnknownM2
  // from its spot, to the sensor's range); one that sees less is passed over (status
  // no_gain) for the next best. A jump edge just over min_jump_edge_m long often hides
  // only a pocket behind furniture or a wall's end, and a scan there adds nothing. On
  // the 20 IPA maps: 1571 -> 1362 scans, every run done, least explored share 101.3% ->
  // 101.4%, plain P / R / IoU 0.953 / 0.944 / 0.862 -> 0.953 / 0.948 / 0.868, furnished
  // 0.947 / 0.901 / 0.820 -> 0.947 / 0.902 / 0.827. A first version whose rays stopped at
  // any obstacle took 1275 scans (plain IoU 0.853), but on geb079 it saw 177 m^2 where
  // the robot sees 231 without the check (now 198). 0 = off (the paper's criterion).
  double min_gain_m2 = 0.5;
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("candidate_distance_m", candidate_distance_m);
    v("search_step_m", search_step_m);
    v("search_max_m", search_max_m);
    v("k1", k1);
    v("k2", k2);
    v("visited_radius_m", visited_radius_m);
    v("min_path_m", min_path_m);
    v("closed_probe_m", closed_probe_m);
    v("min_open_fraction", min_open_fraction);
    v("unreachable_retries", unreachable_retries);
    v("fallback_radius_m", fallback_radius_m);
    v("peek_gain_m", peek_gain_m);
    v("unbacked_edge_m", unbacked_edge_m);
    v("exact_path_m", exact_path_m);
    v("min_gain_m2", min_gain_m2);
  }
  void Validate() const;
};

struct Candidate {
  // kNoGain: its spot sees less unexplored area than Nbv2dOptions::min_gain_m2.
  enum class Status { kOk, kBlocked, kUnreachable, kVisited, kClosed, kNoGain };
  Vec2 position_world = Vec2::Zero();
  int jump_edge = -1;           // index into the jump edges
  double path_m = 0.0;          // d_j (a lower bound of it while path_exact is false)
  bool path_exact = true;       // see Nbv2dOptions::exact_path_m
  double distance_term = 0.0;   // k1 / d_j
  double angle_term = 0.0;      // k2 * sum_i alpha_ij
  double score = 0.0;           // I_j
  // The unexplored area its spot sees (VisibleUnknownM2, counted until it reaches
  // min_gain_m2); negative when it was not looked at (only the leaders are).
  double visible_unknown_m2 = -1.0;
  Status status = Status::kOk;
};
const char* ToString(Candidate::Status s);

struct Nbv2dResult {
  std::vector<Candidate> candidates;
  int best = -1;                // index of the chosen candidate, -1 if none
  double k1 = 0.0;              // the weights actually used
  double k2 = 0.0;
};

class Nbv2d {
 public:
  Nbv2d(const Nbv2dOptions& options, double sensor_max_range_m);
  // `visited` are past scan positions, `failed` goals given up (the robot could not
  // reach them, or the loop and stall guards gave them up); a candidate within
  // visited_radius_m of either is spent. `blocked`, the failed goals the robot could not
  // reach, are passed over while an edge looks for its spot (unreachable_retries).
  // `no_gain`, spots an earlier run found to see less than min_gain_m2 (the unexplored
  // space a spot sees only shrinks as the map grows): a leader within visited_radius_m
  // of one is passed over without casting its rays again.
  // `grid` must have an up-to-date traversable mask and `distances` must start at the
  // robot.
  Nbv2dResult Run(const std::vector<JumpEdge>& jump_edges, const OccupancyGrid& grid,
                  const DistanceField& distances, const std::vector<Vec2>& visited,
                  const std::vector<Vec2>& failed, const std::vector<Vec2>& blocked = {},
                  const std::vector<Vec2>& no_gain = {}) const;

 private:
  struct Context;
  // The candidate of jump edge j; with exact_only, every path it relies on is exact.
  Candidate Place(const Context& ctx, int j, bool exact_only) const;
  // The cells of the fallback window (fallback_radius_m around a cell), nearest first,
  // for a grid of this resolution (computed once, kept).
  struct WindowCell {
    int dx, dy;
    int row_order;   // its place in row order (dy, then dx), for ties
    double d_cells;  // its distance from the centre cell, in cells
  };
  const std::vector<WindowCell>& WindowCells(double resolution_m) const;
  Nbv2dOptions options_;
  double sensor_max_range_m_;
  mutable std::vector<WindowCell> window_;
  mutable double window_resolution_m_ = 0.0;
};

// The fraction of samples just beyond `e` (on its unexplored side) that are unknown.
double OpenFraction(const JumpEdge& e, const OccupancyGrid& grid, double probe_m);
// The unexplored area a 360-degree scan from p_world would see within range_m: rays
// over the grid (one per four cells of arc at range_m, 360 to 3600 of them, stepped a
// cell at a time) stop at a wall (kWall: a return of the high band) and add the
// unexplored free cells they pass; past the grid's edge, the rest of a ray's sector
// counts. Furniture does not stop them: the scanner sees over what stands below its
// height, and a cell an obstacle fills at one height of the robot's band may be open at
// the scanner's (on geb079 the robot looks into offices through holes in their walls).
// Counting stops once the area reaches stop_at_m2 (> 0), so a spot that sees enough
// costs a few rays.
double VisibleUnknownM2(const OccupancyGrid& grid, const Vec2& p_world, double range_m,
                        double stop_at_m2 = 0.0);

// Stretches of EP's real boundary that no return backs: a wall line fitted across a door
// seen at a grazing angle (the returns along the wall lie farther apart than the door is
// wide, so the line claims the gap). Along each real edge of `boundary`, a sample per grid
// cell is backed when an occupied cell lies within one cell of it; each run of unbacked
// samples, chained across edges that meet turning by at most max_turn_rad (a door seen at
// a slant is often a bulge of short edges), whose chord is at least min_length_m long comes
// back as a jump edge (explored side on the left, as the boundary runs). At most
// max_samples samples are looked at; past that the rest of the boundary is skipped and
// *skipped (if given) counts its edges.
std::vector<JumpEdge> UnbackedRealEdges(const std::vector<std::pair<Segment2, EdgeKind>>& boundary,
                                        const OccupancyGrid& grid, double min_length_m,
                                        double max_turn_rad, std::size_t max_samples = 4000000,
                                        int* skipped = nullptr);

// The angle at `c` of the triangle (c, e.a, e.b), in [0, pi].
double SubtendedAngleRad(const Vec2& c, const Segment2& e);

}  // namespace roomex

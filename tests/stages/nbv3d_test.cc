#include "stages/nbv3d.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <unordered_map>
#include <vector>

#include "tests/stages/synthetic.h"

namespace roomex {
namespace {

// Room [0.1,5.1] x [0.1,4.1] x [0,2.5] (faces through voxel centres) with a desk:
// top [1.7, 3.7] x [1.5, 2.7] x [0.7, 0.76], panels down to 0.2 m on its +y side (the
// side facing the door) and its -x side, so the 2D phase's scan cannot see under it.
constexpr double kX0 = 1.7, kX1 = 3.7, kY0 = 1.5, kY1 = 2.7;
test::BoxWorld RoomWithTable() {
  test::BoxWorld w;
  w.room = Eigen::AlignedBox3d(Eigen::Vector3d(0.1, 0.1, 0), Eigen::Vector3d(5.1, 4.1, 2.5));
  w.solids.emplace_back(Eigen::Vector3d(kX0, kY0, 0.7), Eigen::Vector3d(kX1, kY1, 0.76));
  w.solids.emplace_back(Eigen::Vector3d(kX0, kY1 - 0.04, 0.2), Eigen::Vector3d(kX1, kY1, 0.7));
  w.solids.emplace_back(Eigen::Vector3d(kX0, kY0, 0.2), Eigen::Vector3d(kX0 + 0.04, kY1, 0.7));
  return w;
}
const Ring2 kFootprint = {{0.1, 0.1}, {5.1, 0.1}, {5.1, 4.1}, {0.1, 4.1}};

VoxelModel MakeModel() {
  return VoxelModel(VoxelOptions{},
                    Eigen::AlignedBox3d(Eigen::Vector3d(-0.3, -0.3, 0), Eigen::Vector3d(5.5, 4.5, 2.8)),
                    kFootprint);
}
OccupancyGrid OpenGrid() {
  OccupancyGrid g(GridOptions{});
  g.MarkExplored({kFootprint});
  std::vector<Vec2> walls;
  for (double t = 0.1; t <= 5.1; t += 0.02) walls.insert(walls.end(), {{t, 0.1}, {t, 4.1}});
  for (double t = 0.1; t <= 4.1; t += 0.02) walls.insert(walls.end(), {{0.1, t}, {5.1, t}});
  g.MarkOccupied(walls);
  g.UpdateTraversable();
  return g;
}
roomex::Scan Scan(const test::BoxWorld& w, VoxelModel* m, const Vec2& p, int id) {
  roomex::Scan scan = test::BoxWorldScan(w, p, SensorOptions{}, id);
  m->Integrate(scan, SensorOptions{}.AngularStepRad());
  m->ClearCylinder(p, BodyOptions{}.radius_m, 0.2, BodyOptions{}.height_m);
  return scan;
}
// Unseen voxels strictly under the table top, above the floor layer.
int UnseenUnderTable(const VoxelModel& m) {
  int n = 0;
  for (double z = 0.1; z < 0.6; z += 0.2)
    for (double y = kY0 + 0.2; y < kY1 - 0.1; y += 0.2)
      for (double x = kX0 + 0.2; x < kX1 - 0.1; x += 0.2) {
        VoxelIndex v;
        if (m.Locate({x, y, z}, &v)) n += m.State(v) == VoxelState::kUnseen;
      }
  return n;
}
bool UnderTable(const VoxelModel& m, const VoxelIndex& v) {
  const Eigen::Vector3d c = m.Center(v);
  // Voxels centred on the desk's edge are half under it.
  const double e = 1e-6;
  return c.x() > kX0 - e && c.x() < kX1 + e && c.y() > kY0 - e && c.y() < kY1 + e &&
         c.z() < 0.7;
}

TEST(Nbv3dTest, ThreeDPhaseLooksUnderTheTableUntilFewerThanVminAreVisible) {
  const test::BoxWorld w = RoomWithTable();
  VoxelModel m = MakeModel();
  const OccupancyGrid g = OpenGrid();
  std::vector<Vec2> visited = {{1.1, 3.5}};  // the 2D phase's scan, by the door
  Scan(w, &m, visited.back(), 0);
  const int unseen_after_2d = UnseenUnderTable(m);
  ASSERT_GT(unseen_after_2d, 15);
  bool looked_under = false;

  Nbv3dOptions paper;
  paper.criterion = Nbv3dOptions::Criterion::kSeen;  // the paper's: unseen voxels only
  paper.coarse_step_m = 0.0;                          // and every candidate scored
  const Nbv3d nbv(paper, SensorOptions{}, BodyOptions{});
  int steps = 0;
  Nbv3dResult r;
  for (; steps < 12; ++steps) {
    const DistanceField df(g, visited.back());
    r = nbv.Run(m, df, visited);
    EXPECT_GT(r.unseen, 0);
    EXPECT_GE(r.frontier, r.potential_seen);
    if (r.room_done) break;
    EXPECT_EQ(r.outcome, Nbv3dResult::Outcome::kView);
    const Candidate3d& best = r.candidates[r.best];
    EXPECT_EQ(r.best_visible, best.visible);
    EXPECT_GE(best.visible, 15);
    EXPECT_EQ(best.visible, static_cast<int>(r.seen_by_best.size()));
    for (const Candidate3d& c : r.candidates) EXPECT_LE(c.visible, best.visible);
    looked_under |= std::any_of(r.seen_by_best.begin(), r.seen_by_best.end(),
                                [&](const VoxelIndex& v) { return UnderTable(m, v); });
    const Vec2 goal = best.sensor_world.head<2>();
    Scan(w, &m, goal, steps + 1);
    visited.push_back(goal);
  }
  EXPECT_TRUE(r.room_done);
  // Closed because the best single candidate sees fewer than V_min, and it says how
  // many: PS (the union over candidates) may exceed V_min while the best is below it.
  ASSERT_EQ(r.outcome, Nbv3dResult::Outcome::kBelowVmin);
  ASSERT_GE(r.best, 0);
  EXPECT_EQ(r.best_visible, r.candidates[r.best].visible);
  EXPECT_LT(r.best_visible, 15);
  EXPECT_TRUE(looked_under);  // a 3D view was chosen that sees under the desk
  EXPECT_GE(steps, 1);
  EXPECT_LT(steps, 12);
  // Done means no candidate sees V_min frontier voxels.
  for (const Candidate3d& c : r.candidates) EXPECT_LT(c.visible, 15);
  EXPECT_LT(UnseenUnderTable(m), unseen_after_2d);
}

// The fraction of the room's own faces (floor, ceiling, walls; samples 0.05 m apart)
// that lie within `tolerance_m` of a scanned point.
class FaceCoverage {
 public:
  explicit FaceCoverage(const test::BoxWorld& w) {
    const Eigen::AlignedBox3d& b = w.room;
    for (int axis = 0; axis < 3; ++axis)
      for (double side : {b.min()[axis], b.max()[axis]}) {
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        for (double a = b.min()[u] + 0.025; a < b.max()[u]; a += 0.05)
          for (double c = b.min()[v] + 0.025; c < b.max()[v]; c += 0.05) {
            Eigen::Vector3d p;
            p[axis] = side;
            p[u] = a;
            p[v] = c;
            samples_.push_back(p);
          }
      }
  }
  void Add(const roomex::Scan& scan) {
    for (const auto& q : scan.points_sensor->points) {
      const Eigen::Vector3d p = scan.T_world_sensor * Eigen::Vector3d(q.x, q.y, q.z);
      if (p.allFinite()) points_[Cell(p)].push_back(p);
    }
  }
  double At(double tolerance_m) const {
    int covered = 0;
    for (const Eigen::Vector3d& s : samples_) {
      bool near = false;
      const Eigen::Vector3i c = Cell(s);
      for (int dz = -1; dz <= 1 && !near; ++dz)
        for (int dy = -1; dy <= 1 && !near; ++dy)
          for (int dx = -1; dx <= 1 && !near; ++dx) {
            const auto it = points_.find(Eigen::Vector3i(c + Eigen::Vector3i(dx, dy, dz)));
            if (it == points_.end()) continue;
            for (const Eigen::Vector3d& p : it->second) near |= (p - s).norm() <= tolerance_m;
          }
      covered += near;
    }
    return double(covered) / samples_.size();
  }

 private:
  static constexpr double kCell = 0.02;
  static Eigen::Vector3i Cell(const Eigen::Vector3d& p) {
    return (p / kCell).array().floor().cast<int>();
  }
  struct Hash {
    std::size_t operator()(const Eigen::Vector3i& c) const {
      return (std::size_t(c.x()) * 73856093u) ^ (std::size_t(c.y()) * 19349663u) ^
             (std::size_t(c.z()) * 83492791u);
    }
  };
  std::vector<Eigen::Vector3d> samples_;
  std::unordered_map<Eigen::Vector3i, std::vector<Eigen::Vector3d>, Hash> points_;
};

TEST(Nbv3dTest, TheDensityCriterionTakesAViewTheSeenCriterionSkipsAndCoversMoreAtTwoCentimetres) {
  const test::BoxWorld w = RoomWithTable();
  VoxelModel m = MakeModel();
  const OccupancyGrid g = OpenGrid();
  FaceCoverage coverage(w);
  std::vector<Vec2> visited = {{1.1, 3.5}};
  coverage.Add(Scan(w, &m, visited.back(), 0));
  // The paper's criterion explores the room until it is done.
  Nbv3dOptions seen_options;
  seen_options.criterion = Nbv3dOptions::Criterion::kSeen;
  const Nbv3d seen(seen_options, SensorOptions{}, BodyOptions{});
  Nbv3dResult r;
  for (int step = 1; step < 12; ++step) {
    r = seen.Run(m, DistanceField(g, visited.back()), visited);
    if (r.room_done) break;
    visited.push_back(r.candidates[r.best].sensor_world.head<2>());
    coverage.Add(Scan(w, &m, visited.back(), step));
  }
  ASSERT_TRUE(r.room_done);
  ASSERT_EQ(r.outcome, Nbv3dResult::Outcome::kBelowVmin);
  const double at_2cm_seen = coverage.At(0.02);
  // The density criterion still sees surface sampled too coarsely, and goes to it.
  const Nbv3d density(Nbv3dOptions{}, SensorOptions{}, BodyOptions{});
  const Nbv3dResult d = density.Run(m, DistanceField(g, visited.back()), visited);
  ASSERT_EQ(d.outcome, Nbv3dResult::Outcome::kView);
  EXPECT_GT(d.surface, 0);
  EXPECT_GT(d.undersampled, 0);
  EXPECT_LE(d.undersampled, d.surface);
  const Candidate3d& best = d.candidates[d.best];
  EXPECT_GE(best.visible, Nbv3dOptions{}.VMin());
  // What its gain counts is surface, each voxel seen finely enough from the view.
  int surface_gain = 0;
  for (const VoxelIndex& v : d.seen_by_best) {
    if (m.State(v) != VoxelState::kOccupied) continue;
    ++surface_gain;
    EXPECT_LE(SampleSpacingM(best.sensor_world, m.Center(v), m.SurfaceNormal(v),
                             SensorOptions{}.AngularStepRad()),
              Nbv3dOptions{}.target_spacing_m + 1e-9);
  }
  EXPECT_GE(surface_gain, Nbv3dOptions{}.min_visible_voxels);  // beyond the seen V_min
  const int undersampled_before = d.undersampled;
  coverage.Add(Scan(w, &m, best.sensor_world.head<2>(), 99));
  visited.push_back(best.sensor_world.head<2>());
  const double at_2cm_density = coverage.At(0.02);
  EXPECT_GT(at_2cm_density, at_2cm_seen + 0.01)
      << "coverage at 0.02 m: " << at_2cm_seen << " -> " << at_2cm_density;
  // The view sampled what it promised: fewer undersampled voxels are left.
  const Nbv3dResult after = density.Run(m, DistanceField(g, visited.back()), visited);
  EXPECT_LE(after.undersampled, undersampled_before - surface_gain / 2);
}

TEST(Nbv3dTest, ScoringACoarseLatticeThenAroundItsBestFindsNearlyTheBestAtAFractionOfTheCost) {
  const test::BoxWorld w = RoomWithTable();
  VoxelModel m = MakeModel();
  const OccupancyGrid g = OpenGrid();
  Scan(w, &m, {1.1, 3.5}, 0);
  Scan(w, &m, {4.3, 0.9}, 1);
  for (auto criterion : {Nbv3dOptions::Criterion::kSeen, Nbv3dOptions::Criterion::kDensity}) {
    Nbv3dOptions every, coarse;
    every.criterion = coarse.criterion = criterion;
    every.coarse_step_m = 0.0;
    const DistanceField df(g, {4.3, 0.9});
    const Nbv3dResult all = Nbv3d(every, SensorOptions{}, BodyOptions{}).Run(m, df, {});
    const Nbv3dResult some = Nbv3d(coarse, SensorOptions{}, BodyOptions{}).Run(m, df, {});
    SCOPED_TRACE(ToString(criterion));
    ASSERT_EQ(all.potential_positions, some.potential_positions);
    EXPECT_EQ(all.scored, all.potential_positions);
    EXPECT_LT(some.scored, all.scored / 2);
    ASSERT_GE(all.best, 0);
    ASSERT_GE(some.best, 0);
    EXPECT_GE(some.best_visible, 0.9 * all.best_visible);
    EXPECT_LE(some.best_visible, all.best_visible);
    EXPECT_TRUE(some.candidates[some.best].scored);
  }
}

TEST(Nbv3dTest, CandidatesUnderTheTableOrOutsideTheMapAreRejected) {
  const test::BoxWorld w = RoomWithTable();
  VoxelModel m = MakeModel();
  Scan(w, &m, {1.1, 1.1}, 0);
  Scan(w, &m, {4.1, 3.1}, 1);
  const OccupancyGrid g = OpenGrid();
  const DistanceField df(g, {1.1, 1.1});
  const Nbv3d nbv(Nbv3dOptions{}, SensorOptions{}, BodyOptions{});
  const Nbv3dResult r = nbv.Run(m, df, {});
  EXPECT_GT(r.potential_positions, 20);
  EXPECT_GT(r.rejected_collision, 0);
  for (const Candidate3d& c : r.candidates) {
    const Vec2 p = c.sensor_world.head<2>();
    // The body (0.3 m) would overlap the desk or a wall (0.05 m slack for voxel faces
    // the body only touches).
    EXPECT_FALSE(p.x() > kX0 - 0.25 && p.x() < kX1 + 0.25 && p.y() > kY0 - 0.25 &&
                 p.y() < kY1 + 0.25)
        << p.transpose();
    EXPECT_TRUE(p.x() > 0.35 && p.x() < 4.85 && p.y() > 0.35 && p.y() < 3.85)
        << p.transpose();
    EXPECT_EQ(m.State(c.voxel), VoxelState::kEmpty);
  }
}

TEST(Nbv3dTest, RoomWithoutCandidatesOrScannerLayerSaysWhy) {
  const test::BoxWorld w = RoomWithTable();
  const OccupancyGrid g = OpenGrid();
  const DistanceField df(g, {1.1, 1.1});
  const Nbv3d nbv(Nbv3dOptions{}, SensorOptions{}, BodyOptions{});
  // Nothing scanned: every voxel unseen, so no candidate passes the body check.
  const Nbv3dResult none = nbv.Run(MakeModel(), df, {});
  EXPECT_TRUE(none.room_done);
  EXPECT_EQ(none.outcome, Nbv3dResult::Outcome::kNoCandidate);
  EXPECT_EQ(none.best_visible, 0);
  // A box lower than the scanner holds no candidate layer at all.
  VoxelModel low(VoxelOptions{}, Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0),
                                                      Eigen::Vector3d(5.2, 4.2, 0.4)));
  const Nbv3dResult flat = nbv.Run(low, df, {});
  EXPECT_TRUE(flat.room_done);
  EXPECT_EQ(flat.outcome, Nbv3dResult::Outcome::kNoScannerLayer);
  (void)w;
}

TEST(Nbv3dTest, VisibilityNeedsEveryVoxelOnTheRayEmptyAndTheTargetInView) {
  const test::BoxWorld w = RoomWithTable();
  VoxelModel m = MakeModel();
  Scan(w, &m, {1.1, 1.1}, 0);
  SensorOptions sensor;
  const Nbv3d nbv(Nbv3dOptions{}, sensor, BodyOptions{});
  const Eigen::Vector3d eye(1.1, 1.1, 1.0);
  VoxelIndex wall, ceiling_above;
  ASSERT_TRUE(m.Locate({5.1, 1.1, 1.1}, &wall));
  ASSERT_TRUE(m.Locate({1.1, 1.1, 2.5}, &ceiling_above));
  EXPECT_TRUE(nbv.Visible(m, eye, 0.0, wall));
  // Straight up is outside the +70 deg beam limit.
  EXPECT_FALSE(nbv.Visible(m, eye, 0.0, ceiling_above));
  // Out of range for a short-range sensor.
  Nbv3dOptions short_range;
  short_range.max_view_range_m = 2.0;
  EXPECT_FALSE(Nbv3d(short_range, sensor, BodyOptions{}).Visible(m, eye, 0.0, wall));
  // A pan-tilt sensor looking forward only does not see behind itself.
  SensorOptions forward = sensor;
  forward.azimuth_min_deg = -90;
  forward.azimuth_max_deg = 90;
  const Nbv3d fwd(Nbv3dOptions{}, forward, BodyOptions{});
  EXPECT_TRUE(fwd.Visible(m, eye, 0.0, wall));
  EXPECT_FALSE(fwd.Visible(m, eye, M_PI, wall));
  // Through the occupied table top: not visible.
  VoxelIndex under;
  ASSERT_TRUE(m.Locate({2.7, 2.1, 0.3}, &under));
  EXPECT_FALSE(nbv.Visible(m, Eigen::Vector3d(2.7, 2.1, 1.5), 0.0, under));
}

}  // namespace
}  // namespace roomex

#include "stages/dense.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>

namespace roomex {
namespace {

Scan ScanOf(const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector3d& origin) {
  Scan s;
  s.T_world_sensor.translation() = origin;
  s.points_sensor = std::make_shared<Cloud>();
  for (const auto& p : pts) s.points_sensor->points.emplace_back(p.x(), p.y(), p.z());
  return s;
}

TEST(DenseModelTest, KeepsOneCentroidPerVoxelAcrossScans) {
  DenseModel d(DenseOptions{});  // 0.02 m
  // Two points in the voxel [0, 0.02)^3 of the world, seen from two scan positions.
  EXPECT_EQ(d.Add(ScanOf({{-0.995f, 0.005f, 0.005f}}, {1, 0, 0})), 1);
  EXPECT_EQ(d.Add(ScanOf({{0.015f, -1.985f, 0.015f}}, {0, 2, 0})), 1);
  // And one in the next voxel along x.
  d.Add(ScanOf({{0.025f, 0.005f, 0.005f}}, {0, 0, 0}));
  ASSERT_EQ(d.size(), 2u);
  Cloud::Ptr c = d.ToCloud();
  ASSERT_EQ(c->size(), 2u);
  if (c->points[0].x > c->points[1].x) std::swap(c->points[0], c->points[1]);
  EXPECT_NEAR(c->points[0].x, 0.01f, 1e-5);
  EXPECT_NEAR(c->points[0].y, 0.01f, 1e-5);
  EXPECT_NEAR(c->points[1].x, 0.025f, 1e-5);
  EXPECT_GT(d.MemoryBytes(), 0u);
}

TEST(DenseModelTest, DropsNonFinitePointsAndHandlesNegativeCoordinates) {
  DenseModel d(DenseOptions{});
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  EXPECT_EQ(d.Add(ScanOf({{nan, 0, 0}, {0, inf, 0}, {-0.001f, -0.001f, -0.001f},
                          {0.001f, 0.001f, 0.001f}},
                         {0, 0, 0})),
            2);
  EXPECT_EQ(d.size(), 2u);  // either side of zero: two voxels
  EXPECT_EQ(d.Add(Scan{}), 0);  // no cloud: a no-op
}

TEST(DenseModelTest, GrowsPastManyVoxelsAndKeepsEveryOne) {
  DenseModel d(DenseOptions{});
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 100; ++j) pts.emplace_back(0.02f * i + 0.01f, 0.02f * j + 0.01f, 0.01f);
  d.Add(ScanOf(pts, {0, 0, 0}));
  d.Add(ScanOf(pts, {0, 0, 0}));  // the same voxels again: no new ones
  EXPECT_EQ(d.size(), 10000u);
  const Cloud::Ptr c = d.ToCloud();
  ASSERT_EQ(c->size(), 10000u);
  double sx = 0;
  for (const auto& p : c->points) sx += p.x;
  EXPECT_NEAR(sx / 10000.0, 0.02 * 49.5 + 0.01, 1e-4);
}

TEST(DenseModelTest, FilterEdgeIsValidated) {
  DenseOptions o;
  o.voxel_size_m = 0.0;
  EXPECT_THROW(DenseModel{o}, std::invalid_argument);
}

// A store in memory (the session's writes files: io/formats/dense_tiles.h).
class MapStore : public DenseTileStore {
 public:
  void Append(const DenseTileKey& t, const std::vector<DenseVoxel>& v) override {
    tiles[t].insert(tiles[t].end(), v.begin(), v.end());
  }
  void Replace(const DenseTileKey& t, const std::vector<DenseVoxel>& v) override { tiles[t] = v; }
  std::vector<DenseVoxel> Read(const DenseTileKey& t) const override { return tiles.at(t); }
  void Remove(const DenseTileKey& t) override { tiles.erase(t); }
  std::map<DenseTileKey, std::vector<DenseVoxel>> tiles;
};

std::vector<std::array<float, 3>> Sorted(const Cloud& c) {
  std::vector<std::array<float, 3>> v;
  for (const auto& p : c.points) v.push_back({p.x, p.y, p.z});
  std::sort(v.begin(), v.end());
  return v;
}

// A robot driving along a 60 m corridor: every scan sees the walls near it and a few
// returns far down the corridor (which land in tiles already written out). The model
// whose tiles went to the store and came back holds exactly the points of the one that
// kept everything, and holds less in memory.
TEST(DenseModelTest, SpilledTilesGiveExactlyThePointsOfAModelKeptInMemory) {
  DenseOptions o;
  o.tile_m = 4.0;
  o.spill_after_scans = 2;
  DenseModel kept(o), spilled(o);
  MapStore store;
  spilled.SetTileStore(&store);
  for (int s = 0; s < 60; ++s) {
    const Eigen::Vector3d origin(1.0 * s, 1.0, 1.0);
    std::vector<Eigen::Vector3f> pts;
    for (int i = -150; i <= 150; ++i)    // the walls within 3 m
      for (int z = 0; z < 25; ++z)
        for (const float wall_y : {-1.0f, 1.0f})
          pts.emplace_back(0.01f * i + 0.003f * (s % 3), wall_y, 0.05f * z - 0.9f);
    for (int far = 0; far < 40; ++far)  // down the corridor, behind the robot: at x = s / 2
      pts.emplace_back(-0.5f * s + 0.01f * far, -0.1f, 0.013f * far - 0.5f);
    const Scan scan = ScanOf(pts, origin);
    kept.Add(scan);
    spilled.Add(scan);
  }
  EXPECT_GT(spilled.tiles_spilled(), 10);
  EXPECT_GT(spilled.tiles_appended(), 0);  // later returns appended to tiles on disk
  EXPECT_LT(spilled.MemoryBytes(), kept.MemoryBytes() / 3);
  const Cloud::Ptr a = kept.ToCloud(), b = spilled.ToCloud();
  EXPECT_EQ(spilled.CountPoints(), kept.size());
  EXPECT_EQ(a->size(), kept.size());
  EXPECT_EQ(Sorted(*a), Sorted(*b));  // bit for bit
  std::size_t streamed = 0;
  spilled.ForEachTile([&](const Cloud& tile) { streamed += tile.size(); });
  EXPECT_EQ(streamed, kept.size());
}

// The 60 m corridor again, with tiles never old enough to spill by age: unbounded, the
// model holds every tile; under memory_max_mb the tiles left alone longest go to the
// store first (returns far down the corridor then start tables that are appended), the
// model never holds much more than its budget and the tiles of the last scan, and its
// points are exactly those of the model kept in memory.
TEST(DenseModelTest, TilesInMemoryStayUnderTheirBudgetWhateverTheirAge) {
  DenseOptions o;
  o.tile_m = 4.0;
  o.spill_after_scans = 1000;
  DenseOptions unbounded = o;
  unbounded.memory_max_mb = 1e6;
  o.memory_max_mb = 1.0;
  DenseModel kept(o), bounded(o);
  DenseModel grows(unbounded);
  MapStore bounded_store, grows_store;
  bounded.SetTileStore(&bounded_store);
  grows.SetTileStore(&grows_store);
  std::size_t bounded_max = 0;
  for (int s = 0; s < 60; ++s) {
    std::vector<Eigen::Vector3f> pts;
    for (int i = -150; i <= 150; ++i)
      for (int z = 0; z < 25; ++z)
        for (const float wall_y : {-1.0f, 1.0f}) pts.emplace_back(0.01f * i, wall_y, 0.05f * z - 0.9f);
    for (int far = 0; far < 40; ++far)
      pts.emplace_back(-0.5f * s + 0.01f * far, -0.1f, 0.013f * far - 0.5f);
    const Scan scan = ScanOf(pts, Eigen::Vector3d(1.0 * s, 1.0, 1.0));
    kept.Add(scan);
    bounded.Add(scan);
    grows.Add(scan);
    bounded_max = std::max(bounded_max, bounded.MemoryBytes());
  }
  EXPECT_EQ(grows.tiles_spilled(), 0);
  EXPECT_GT(grows.MemoryBytes(), 5000000u);    // 15 tiles of ~10,000 voxels
  EXPECT_LT(bounded_max, 1000000u + 1300000u);  // the budget, plus the last scan's 3 tiles
  EXPECT_GT(bounded.tiles_spilled(), 10);
  EXPECT_GT(bounded.tiles_appended(), 0);
  EXPECT_EQ(Sorted(*kept.ToCloud()), Sorted(*bounded.ToCloud()));
}

// Two tiles, the robot going back and forth between them: every visit appends the same
// voxels again. Once a tile's records pass twice its voxels (and 4096) it is compacted,
// so the store stays near the model's size instead of growing with the visits, and
// size() stays within twice the truth.
TEST(DenseModelTest, ATileAppendedOnEveryVisitIsCompactedSoTheStoreStaysNearTheModel) {
  DenseOptions o;
  o.spill_after_scans = 1;
  DenseModel kept(o), spilled(o);
  MapStore store;
  spilled.SetTileStore(&store);
  for (int s = 0; s < 200; ++s) {
    std::vector<Eigen::Vector3f> pts;
    const float x0 = s % 2 == 0 ? 1.0f : 9.0f;  // tile 0 or tile 2
    for (int i = 0; i < 30; ++i)
      for (int z = 0; z < 20; ++z) pts.emplace_back(x0, 0.05f * i + 0.5f, 0.05f * z);
    const Scan scan = ScanOf(pts, Eigen::Vector3d(x0, 1.0, 1.0));
    kept.Add(scan);
    spilled.Add(scan);
  }
  std::size_t records = 0;
  for (const auto& [key, voxels] : store.tiles) records += voxels.size();
  EXPECT_GT(spilled.tiles_compacted(), 4);
  EXPECT_LE(records, 2u * (4096u + 600u));  // 2 tiles of 600 voxels, 100 visits each
  EXPECT_LE(spilled.size(), 2 * kept.size() + 2 * 4096u);
  EXPECT_EQ(spilled.CountPoints(), kept.size());
  EXPECT_EQ(Sorted(*kept.ToCloud()), Sorted(*spilled.ToCloud()));
}

// A voxel at its count limit across a spill: the later returns fill it up to the limit
// (at their mean offset) instead of being dropped whole, so its centroid is where the
// model kept in memory has it.
TEST(DenseModelTest, AVoxelSaturatedAcrossASpillKeepsItsCentroid) {
  DenseOptions o;
  o.spill_after_scans = 1;
  DenseModel kept(o), spilled(o);
  MapStore store;
  spilled.SetTileStore(&store);
  const Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // points in the world frame
  const Scan first = ScanOf({{0.001f, 0.001f, 0.001f}}, origin);
  const Scan away = ScanOf({{9.0f, 9.0f, 1.0f}}, origin);
  const Scan many =
      ScanOf(std::vector<Eigen::Vector3f>(1 << 20, Eigen::Vector3f(0.019f, 0.019f, 0.019f)), origin);
  for (const Scan* s : {&first, &away, &many, &away}) {
    kept.Add(*s);
    spilled.Add(*s);
  }
  ASSERT_GT(spilled.tiles_appended(), 0);
  auto centroid_near_origin = [](const DenseModel& m) {
    const Cloud::Ptr cloud = m.ToCloud();
    for (const auto& p : cloud->points)
      if (p.x < 1.0f) return Eigen::Vector3f(p.x, p.y, p.z);
    return Eigen::Vector3f(-1.0f, -1.0f, -1.0f);
  };
  EXPECT_LT((centroid_near_origin(kept) - centroid_near_origin(spilled)).norm(), 1e-4f);
  EXPECT_NEAR(centroid_near_origin(spilled).x(), 0.019f, 1e-4f);
}

// Far from the origin a float sum of many returns loses the centroid; the integer
// offsets do not.
TEST(DenseModelTest, CentroidsStayExactFarFromTheOrigin) {
  DenseModel d(DenseOptions{});
  std::vector<Eigen::Vector3f> pts(5000, Eigen::Vector3f(0.005f, 0.005f, 0.005f));
  d.Add(ScanOf(pts, {4000.0, -3000.0, 1.0}));
  const Cloud::Ptr c = d.ToCloud();
  ASSERT_EQ(c->size(), 1u);
  EXPECT_NEAR(c->points[0].x, 4000.005, 1e-3);
  EXPECT_NEAR(c->points[0].y, -2999.995, 1e-3);
  EXPECT_NEAR(c->points[0].z, 1.005, 1e-4);
}

// A voxel's count stops at 2^20 returns, so that its integer sums cannot overflow: the
// rest are counted as skipped and the centroid stays where the returns are.
TEST(DenseModelTest, AVoxelPastItsCountLimitCountsTheReturnsItSkips) {
  DenseModel d(DenseOptions{});
  const std::vector<Eigen::Vector3f> pts((1u << 20) + 5, Eigen::Vector3f(0.019f, 0.001f, 0.01f));
  d.Add(ScanOf(pts, {0, 0, 0}));
  EXPECT_EQ(d.points_saturated(), 5u);
  const Cloud::Ptr c = d.ToCloud();
  ASSERT_EQ(c->size(), 1u);
  EXPECT_NEAR(c->points[0].x, 0.019, 1e-5);
  EXPECT_NEAR(c->points[0].y, 0.001, 1e-5);
}

}  // namespace
}  // namespace roomex

// The dense model: every scan in the world frame, voxel-filtered (one point per voxel,
// the centroid of the returns that fell into it). PCL's VoxelGrid is not used because
// its 32-bit voxel index overflows at 0.02 m over a building (2000^3 > 2^31 voxels);
// an open-addressing hash of 21-bit-per-axis voxel keys covers +-20 km at 0.02 m in
// about 34 bytes per voxel (std::unordered_map took 65).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "stages/types.h"

namespace roomex {

struct DenseOptions {
  double voxel_size_m = 0.02;  // voxel-filter edge of the dense cloud
  // The model is kept in square tiles (columns) of tile_m; with a tile store attached, a
  // tile no scan has added to in the last spill_after_scans scans is appended to the
  // store and freed (a later scan that reaches it starts a new table, appended in turn;
  // the store is read only when the model is), so that memory follows the robot, not
  // the building.
  double tile_m = 4.0;
  int spill_after_scans = 8;
  // All tiles in memory together stay under this: past it, the tiles left alone longest
  // go to the store first, whatever their age; only the tiles the last scan added to
  // stay. Without it, what the last spill_after_scans scans touched is held, and that
  // grows with the length of corridor a scan sees down.
  double memory_max_mb = 48.0;

  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("voxel_size_m", voxel_size_m);
    v("tile_m", tile_m);
    v("spill_after_scans", spill_after_scans);
    v("memory_max_mb", memory_max_mb);
  }
  void Validate() const;       // throws std::invalid_argument naming the field
};

// One voxel of the dense model: its key (+1; 0 marks an empty slot), the sum of its
// returns' offsets from the voxel's corner in 1/4096 of the voxel edge (integers, so
// sums merge exactly in any order) and their count. The centroid is the corner plus
// (sum / count + 0.5) / 4096 edges.
struct DenseVoxel {
  std::uint64_t key;
  std::uint32_t sum[3];
  std::uint32_t count;
};
struct DenseTileKey {
  std::int32_t x = 0, y = 0;  // tile (x, y) covers [x, x + 1) * tile_m, [y, y + 1) * tile_m
  bool operator<(const DenseTileKey& o) const { return x != o.x ? x < o.x : y < o.y; }
  bool operator==(const DenseTileKey& o) const { return x == o.x && y == o.y; }
};

// Where the dense model's tiles go while the robot is away (a run folder, for the
// session; io/formats/dense_tiles.h). A tile is what was appended to it, in order; a
// voxel may come more than once (the model sums them). Each call throws
// std::runtime_error naming what failed; a table that cannot be appended stays in memory.
class DenseTileStore {
 public:
  virtual ~DenseTileStore() = default;
  virtual void Append(const DenseTileKey& tile, const std::vector<DenseVoxel>& voxels) = 0;
  // The tile becomes exactly `voxels` (a compaction: all or nothing).
  virtual void Replace(const DenseTileKey& tile, const std::vector<DenseVoxel>& voxels) = 0;
  virtual std::vector<DenseVoxel> Read(const DenseTileKey& tile) const = 0;
  virtual void Remove(const DenseTileKey& tile) = 0;
};

class DenseModel {
 public:
  explicit DenseModel(const DenseOptions& options = {});
  // Tiles spill to `store` (not owned; it must outlive the model); null keeps all in
  // memory.
  void SetTileStore(DenseTileStore* store) { store_ = store; }
  // Adds the finite points of `scan` (placed by T_world_sensor); returns how many. Then
  // spills the tiles it left alone long enough, and more if memory_max_mb asks (with a
  // store). A spill appends without reading the store, so its cost is the table's bytes;
  // only a tile whose records pass twice its voxels (and 4096) is read, merged and
  // replaced, so that the store stays within about twice the model.
  int Add(const Scan& scan);
  // The filtered cloud in the world frame (one centroid per voxel), tile by tile in tile
  // order, each in hash order. Reads spilled tiles back: for small models; exports
  // stream with ForEachTile.
  Cloud::Ptr ToCloud() const;
  // Each non-empty tile's centroids, in tile order; a spilled tile is read back and
  // merged with what came after it, one tile at a time.
  void ForEachTile(const std::function<void(const Cloud&)>& fn) const;
  std::size_t CountPoints() const;  // exact, reading spilled tiles back (once per Add)
  // Voxels so far: exact while nothing is spilled; with spilled tiles, a voxel appended
  // to a tile more than once counts each time until the tile is compacted (an upper
  // bound, at most about twice the truth).
  std::size_t size() const { return size_; }
  // Of the tables in memory: after each Add with a store, under memory_max_mb unless the
  // last scan's tiles alone pass it or the store refuses.
  std::size_t MemoryBytes() const;
  int tiles_spilled() const { return spills_; }    // appends to the store so far
  int tiles_appended() const { return appends_; }  // of them, to a tile already there
  int tiles_compacted() const { return compactions_; }
  std::size_t points_saturated() const { return saturated_; }  // returns past a voxel's count limit
  const DenseOptions& options() const { return options_; }

 private:
  struct Table {  // open addressing, power-of-two size, linear probing, load <= 0.7
    std::vector<DenseVoxel> slots;
    std::size_t size = 0;
    DenseVoxel& Find(std::uint64_t key);
    void Grow();
    void Merge(const DenseVoxel& v);  // adds v's sums and count to its voxel
    std::vector<DenseVoxel> Voxels() const;  // the filled slots
  };
  struct Tile {
    Table table;             // the whole tile, or (spilled) what came after the spills
    bool spilled = false;    // the store holds the tile's earlier tables
    long last_scan = 0;      // the last scan that added to it
    std::size_t records_on_disk = 0;  // voxel records in the store, repeats included
    std::size_t voxels_on_disk = 0;   // distinct ones at the first spill or last compaction
  };
  void Spill();
  bool SpillTile(const DenseTileKey& key, Tile* t);  // false: the store refused
  static Table Merged(const std::vector<DenseVoxel>& on_disk, const Table& later);
  Table Merged(const DenseTileKey& key, const Tile& t) const;  // the tile whole
  void Centroids(const std::vector<DenseVoxel>& voxels, Cloud* out) const;
  DenseOptions options_;
  DenseTileStore* store_ = nullptr;
  std::map<DenseTileKey, Tile> tiles_;
  std::size_t size_ = 0;
  std::size_t saturated_ = 0;
  long scans_ = 0;
  // CountPoints' last answer and the scans it counted (-1: none yet), since a count
  // reads every spilled tile back.
  mutable std::size_t counted_points_ = 0;
  mutable long counted_scans_ = -1;
  int spills_ = 0, appends_ = 0, compactions_ = 0;
};

}  // namespace roomex

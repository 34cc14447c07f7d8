#include "stages/dense.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace roomex {
namespace {
constexpr std::int64_t kHalf = 1 << 20;        // voxel indices are offset into [0, 2^21)
constexpr std::uint32_t kSubdivisions = 4096;  // offsets within a voxel, per axis
// A voxel's count stops here, so that its sums (< 4096 each) fit 32 bits.
constexpr std::uint32_t kMaxCount = 1u << 20;
}  // namespace

void DenseOptions::Validate() const {
  if (!(voxel_size_m >= 0.001 && voxel_size_m <= 1.0))
    throw std::invalid_argument("dense.voxel_size_m: must be in [0.001, 1] m");
  if (!(tile_m >= 0.5 && tile_m <= 1000.0))
    throw std::invalid_argument("dense.tile_m: must be in [0.5, 1000] m");
  if (spill_after_scans < 1 || spill_after_scans > 100000)
    throw std::invalid_argument("dense.spill_after_scans: must be in [1, 100000]");
  if (!(memory_max_mb >= 0.0 && memory_max_mb <= 1e6))
    throw std::invalid_argument("dense.memory_max_mb: must be in [0, 1e6] MB");
}

DenseModel::DenseModel(const DenseOptions& options) : options_(options) {
  options_.Validate();
}

DenseVoxel& DenseModel::Table::Find(std::uint64_t key) {
  // SplitMix64's finaliser spreads neighbouring voxel keys over the table.
  std::uint64_t h = key;
  h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ULL;
  h = (h ^ (h >> 27)) * 0x94d049bb133111ebULL;
  h ^= h >> 31;
  const std::size_t mask = slots.size() - 1;
  for (std::size_t i = h & mask;; i = (i + 1) & mask)
    if (slots[i].key == key || slots[i].key == 0) return slots[i];
}

void DenseModel::Table::Grow() {
  std::vector<DenseVoxel> old(std::max<std::size_t>(256, 2 * slots.size()),
                              DenseVoxel{0, {0, 0, 0}, 0});
  old.swap(slots);
  for (const DenseVoxel& v : old)
    if (v.key != 0) Find(v.key) = v;
}

void DenseModel::Table::Merge(const DenseVoxel& v) {
  if (10 * (size + 1) > 7 * slots.size()) Grow();
  DenseVoxel& c = Find(v.key);
  if (c.key == 0) {
    c = v;
    ++size;
    return;
  }
  if (c.count + v.count > kMaxCount) {
    // Saturated (the sums must fit 32 bits): as many of v's returns as fit, at v's mean
    // offset (kept in memory, the first of them would have been added one by one).
    const std::uint32_t take = kMaxCount - c.count;
    for (int k = 0; k < 3; ++k)
      c.sum[k] += static_cast<std::uint32_t>(static_cast<std::uint64_t>(v.sum[k]) * take / v.count);
    c.count = kMaxCount;
    return;
  }
  for (int k = 0; k < 3; ++k) c.sum[k] += v.sum[k];
  c.count += v.count;
}

std::vector<DenseVoxel> DenseModel::Table::Voxels() const {
  std::vector<DenseVoxel> out;
  out.reserve(size);
  for (const DenseVoxel& v : slots)
    if (v.key != 0) out.push_back(v);
  return out;
}

int DenseModel::Add(const Scan& scan) {
  ++scans_;
  if (!scan.points_sensor) return 0;
  const Eigen::Isometry3f T = scan.T_world_sensor.cast<float>();
  const double inv = 1.0 / options_.voxel_size_m;
  const double inv_tile = 1.0 / options_.tile_m;
  int added = 0;
  Tile* tile = nullptr;  // the last point's: neighbouring returns share their tile
  DenseTileKey tile_key;
  for (const auto& q : scan.points_sensor->points) {
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) continue;
    const Eigen::Vector3f p = T * Eigen::Vector3f(q.x, q.y, q.z);
    std::uint64_t key = 0;
    std::uint32_t offset[3];
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      const double f = p[k] * inv;
      const double cell = std::floor(f);
      const std::int64_t i = static_cast<std::int64_t>(cell) + kHalf;
      if (!(i >= 0 && i < 2 * kHalf)) ok = false;
      key = (key << 21) | static_cast<std::uint64_t>(i & (2 * kHalf - 1));
      offset[k] = std::min<std::uint32_t>(kSubdivisions - 1,
                                          static_cast<std::uint32_t>((f - cell) * kSubdivisions));
    }
    if (!ok) continue;  // beyond +-20 km at 0.02 m: tile indices below fit in 32 bits
    const DenseTileKey tk{static_cast<std::int32_t>(std::floor(p.x() * inv_tile)),
                          static_cast<std::int32_t>(std::floor(p.y() * inv_tile))};
    if (!tile || !(tk == tile_key)) {
      tile = &tiles_[tk];
      tile_key = tk;
      tile->last_scan = scans_;
    }
    ++added;
    Table& table = tile->table;
    if (10 * (table.size + 1) > 7 * table.slots.size()) table.Grow();
    DenseVoxel& c = table.Find(key + 1);
    if (c.key == 0) {
      c = DenseVoxel{key + 1, {0, 0, 0}, 0};
      ++table.size;
      ++size_;
    }
    if (c.count >= kMaxCount) {
      ++saturated_;
      continue;
    }
    for (int k = 0; k < 3; ++k) c.sum[k] += offset[k];
    ++c.count;
  }
  Spill();
  return added;
}

DenseModel::Table DenseModel::Merged(const std::vector<DenseVoxel>& on_disk, const Table& later) {
  // Sized once for every record (load at most 0.7 even if no voxel repeats): no rehash.
  Table merged;
  std::size_t slots = 256;
  while (10 * (on_disk.size() + later.size + 1) > 7 * slots) slots *= 2;
  merged.slots.assign(slots, DenseVoxel{0, {0, 0, 0}, 0});
  for (const DenseVoxel& v : on_disk) merged.Merge(v);
  for (const DenseVoxel& v : later.slots)
    if (v.key != 0) merged.Merge(v);
  return merged;
}

DenseModel::Table DenseModel::Merged(const DenseTileKey& key, const Tile& t) const {
  return Merged(t.spilled ? store_->Read(key) : std::vector<DenseVoxel>(), t.table);
}

bool DenseModel::SpillTile(const DenseTileKey& key, Tile* t) {
  try {
    store_->Append(key, t->table.Voxels());
  } catch (const std::runtime_error&) {
    return false;  // the store could not take it (a full disk): it stays in memory
  }
  if (t->spilled) ++appends_;
  else t->voxels_on_disk = t->table.size;  // one chunk: no voxel twice
  t->records_on_disk += t->table.size;
  t->table = Table();
  t->spilled = true;
  ++spills_;
  // Each return visit appends a chunk: once the records pass twice the voxels, the tile
  // is merged and rewritten (amortised: it has doubled since the last time).
  if (t->records_on_disk > std::max<std::size_t>(4096, 2 * t->voxels_on_disk)) {
    try {
      const Table merged = Merged(store_->Read(key), Table());
      store_->Replace(key, merged.Voxels());
      size_ -= t->records_on_disk - merged.size;  // each voxel counted once again
      t->records_on_disk = t->voxels_on_disk = merged.size;
      ++compactions_;
    } catch (const std::runtime_error&) {
      // Not compacted (a full disk): the appended chunks still hold every voxel.
    }
  }
  return true;
}

void DenseModel::Spill() {
  if (!store_) return;
  for (auto& [key, t] : tiles_) {
    if (t.table.size == 0 || scans_ - t.last_scan < options_.spill_after_scans) continue;
    SpillTile(key, &t);
  }
  const double budget = options_.memory_max_mb * 1e6;
  std::size_t bytes = MemoryBytes();
  if (static_cast<double>(bytes) <= budget) return;
  const double target = 0.8 * budget;  // some room, so that it is not every scan
  std::vector<std::pair<long, DenseTileKey>> by_age;  // left alone longest first
  for (const auto& [key, t] : tiles_)
    if (t.table.size > 0 && t.last_scan < scans_) by_age.emplace_back(t.last_scan, key);
  std::sort(by_age.begin(), by_age.end());
  for (const auto& [last_scan, key] : by_age) {
    if (static_cast<double>(bytes) <= target) break;
    Tile& t = tiles_[key];
    const std::size_t freed = t.table.slots.capacity() * sizeof(DenseVoxel);
    if (SpillTile(key, &t)) bytes -= freed;
  }
}

void DenseModel::Centroids(const std::vector<DenseVoxel>& voxels, Cloud* out) const {
  const double edge = options_.voxel_size_m;
  for (const DenseVoxel& c : voxels) {
    if (c.key == 0 || c.count == 0) continue;
    const std::uint64_t k = c.key - 1;
    const std::int64_t i[3] = {static_cast<std::int64_t>((k >> 42) & (2 * kHalf - 1)) - kHalf,
                               static_cast<std::int64_t>((k >> 21) & (2 * kHalf - 1)) - kHalf,
                               static_cast<std::int64_t>(k & (2 * kHalf - 1)) - kHalf};
    float p[3];
    for (int a = 0; a < 3; ++a)
      p[a] = static_cast<float>(
          edge * (static_cast<double>(i[a]) +
                  (static_cast<double>(c.sum[a]) / c.count + 0.5) / kSubdivisions));
    out->points.emplace_back(p[0], p[1], p[2]);
  }
}

void DenseModel::ForEachTile(const std::function<void(const Cloud&)>& fn) const {
  Cloud tile;
  for (const auto& [key, t] : tiles_) {
    tile.points.clear();
    if (t.spilled) Centroids(Merged(key, t).slots, &tile);
    else Centroids(t.table.slots, &tile);
    if (tile.points.empty()) continue;
    tile.width = static_cast<std::uint32_t>(tile.points.size());
    tile.height = 1;
    tile.is_dense = true;
    fn(tile);
  }
}

std::size_t DenseModel::CountPoints() const {
  if (counted_scans_ == scans_) return counted_points_;  // nothing added since
  std::size_t n = 0;
  for (const auto& [key, t] : tiles_) n += t.spilled ? Merged(key, t).size : t.table.size;
  counted_points_ = n;
  counted_scans_ = scans_;
  return n;
}

Cloud::Ptr DenseModel::ToCloud() const {
  auto cloud = std::make_shared<Cloud>();
  if (spills_ == 0) cloud->points.reserve(size_);  // exact only then
  ForEachTile([&](const Cloud& tile) {
    cloud->points.insert(cloud->points.end(), tile.points.begin(), tile.points.end());
  });
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());
  cloud->height = 1;
  cloud->is_dense = true;
  return cloud;
}

std::size_t DenseModel::MemoryBytes() const {
  std::size_t bytes = tiles_.size() * (sizeof(Tile) + 4 * sizeof(void*));  // the map's nodes
  for (const auto& [key, t] : tiles_) bytes += t.table.slots.capacity() * sizeof(DenseVoxel);
  return bytes;
}

}  // namespace roomex

// The scan store: every accepted scan with its pose, in order of arrival. The 3D stage
// reads scans back from here when a room's model is built, and the exports when the
// building's occupancy is. With a directory, points live on disk (one binary file per
// scan, written when the scan is added) and only poses stay in memory.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "stages/types.h"

namespace roomex {

class ScanStore {
 public:
  // `spill_dir` empty: keep every scan in memory. Otherwise the directory is created.
  explicit ScanStore(std::string spill_dir = "");
  // Points kept by someone else (the run folder's scans/*.pcd): the store holds poses
  // only, writes nothing, and `load(meta)` gives a scan's points back when asked.
  using PointLoader = std::function<Cloud::Ptr(const Scan& meta)>;
  explicit ScanStore(PointLoader load);
  // Keeps the scan; returns its index. Scans are immutable once stored. Throws
  // std::runtime_error naming the file when a spilled scan cannot be written.
  int Add(const Scan& scan);
  int size() const { return static_cast<int>(meta_.size()); }
  // The whole scan (read back from disk when spilled).
  Scan Get(int i) const;
  // Id, stamp and pose only (points_sensor is null when spilled).
  const Scan& Meta(int i) const { return meta_.at(i); }
  // Indices of scans whose sensor origin lies inside `ring` (world x-y).
  std::vector<int> InsideRing(const Ring2& ring) const;
  std::size_t PointCount() const { return points_; }
  bool on_disk() const { return !dir_.empty() || static_cast<bool>(load_); }
  // Its memory: the poses, and the points of scans kept in memory.
  std::size_t MemoryBytes() const {
    return meta_.capacity() * sizeof(Scan) + (on_disk() ? 0 : points_ * sizeof(pcl::PointXYZ));
  }

 private:
  std::string PathOf(int i) const;
  std::string dir_;
  PointLoader load_;
  std::vector<Scan> meta_;
  std::size_t points_ = 0;
};

}  // namespace roomex

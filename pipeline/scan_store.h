// The scan store: every accepted scan with its pose, in order of arrival. The 3D stage
// later reads scans back from here by position.
#pragma once

#include <vector>

#include "stages/types.h"

namespace roomex {

class ScanStore {
 public:
  // Keeps the scan; returns its index. Scans are immutable once stored.
  int Add(const Scan& scan);
  int size() const { return static_cast<int>(scans_.size()); }
  const Scan& at(int i) const { return scans_.at(i); }
  // Indices of scans whose sensor origin lies inside `ring` (world x-y).
  std::vector<int> InsideRing(const Ring2& ring) const;
  std::size_t PointCount() const;

 private:
  std::vector<Scan> scans_;
};

}  // namespace roomex

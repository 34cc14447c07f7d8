// Places in the plane (past scan positions, goals given up) hashed in cells of the radius
// asked about, so that "is p within r of one of them" looks at nine cells instead of
// every place so far: the cost of a query does not grow with the length of the run.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "stages/types.h"

namespace roomex {

class NearPlaces {
 public:
  // r <= 0: no place is ever near.
  NearPlaces(const std::vector<Vec2>& places, double r) : r_(r), cell_(std::max(r, 0.05)) {
    if (r_ <= 0.0) return;
    for (const Vec2& q : places) cells_[CellKey(Index(q.x()), Index(q.y()))].push_back(q);
  }
  // Whether some place lies strictly closer than r to p.
  bool Near(const Vec2& p) const {
    if (r_ <= 0.0 || cells_.empty()) return false;
    const std::int64_t ix = Index(p.x()), iy = Index(p.y());
    for (std::int64_t dy = -1; dy <= 1; ++dy)
      for (std::int64_t dx = -1; dx <= 1; ++dx) {
        const auto it = cells_.find(CellKey(ix + dx, iy + dy));
        if (it == cells_.end()) continue;
        for (const Vec2& q : it->second)
          if ((p - q).norm() < r_) return true;
      }
    return false;
  }

 private:
  std::int64_t Index(double v) const { return static_cast<std::int64_t>(std::floor(v / cell_)); }
  double r_, cell_;
  std::unordered_map<std::int64_t, std::vector<Vec2>> cells_;
};

}  // namespace roomex

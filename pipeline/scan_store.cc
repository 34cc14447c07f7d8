#include "pipeline/scan_store.h"

namespace roomex {

int ScanStore::Add(const Scan& scan) {
  scans_.push_back(scan);
  return static_cast<int>(scans_.size()) - 1;
}

std::vector<int> ScanStore::InsideRing(const Ring2& ring) const {
  std::vector<int> out;
  for (int i = 0; i < size(); ++i) {
    const Eigen::Vector3d o = scans_[i].T_world_sensor.translation();
    bool inside = false;  // even-odd crossing test
    for (std::size_t a = 0, b = ring.size() - 1; a < ring.size(); b = a++) {
      if ((ring[a].y() > o.y()) != (ring[b].y() > o.y()) &&
          o.x() < (ring[b].x() - ring[a].x()) * (o.y() - ring[a].y()) / (ring[b].y() - ring[a].y()) +
                      ring[a].x())
        inside = !inside;
    }
    if (inside) out.push_back(i);
  }
  return out;
}

std::size_t ScanStore::PointCount() const {
  std::size_t n = 0;
  for (const Scan& s : scans_) n += s.points_sensor ? s.points_sensor->size() : 0;
  return n;
}

}  // namespace roomex

// The streaming coverage scorer (sim/coverage.h).
//
// Scoring. Samples are bucketed into cubic cells of the largest tolerance T, and within
// a cell by the main direction of their normal; a batch of points is sorted by cell,
// and each group of points in one cell visits the buckets of the 27 cells around it.
// Per sample the scorer keeps the squared distance to the nearest point within T that
// is not more than behind_m behind the sample's face; a sample within the smallest
// tolerance is final and skipped, a bucket whose samples are all final is skipped, and
// so is one whose faces (one shared normal) the whole group lies behind, so the dense
// near field of a scan and the never-seen outer faces of the slabs cost little. Minimum
// distances do not depend on the order of the points, so batches, copies merged from
// threads and the oracle's scans give the same answer in any order.
#include "sim/coverage.h"

#include <stdexcept>

#include "stages/ring.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace roomex::sim {

struct CoverageScorer::Layout {
  float cell_m = 1.0f;
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();  // corner of cell (0, 0, 0)
  Eigen::AlignedBox3f reach;  // sample bounds grown by the largest tolerance
  // A cell's samples are split into buckets by the main direction of their normal (six
  // classes, and one for two-sided samples); a cell's buckets are contiguous.
  std::unordered_map<std::uint64_t, std::uint32_t> first_bucket_of_cell;
  std::vector<std::uint64_t> bucket_cell;        // the cell key of each bucket
  std::vector<std::uint32_t> bucket_begin;       // samples of bucket b: [begin[b], begin[b+1])
  std::vector<Eigen::AlignedBox3f> bucket_box;   // tight bounds of each bucket's samples
  // When all samples of a bucket lie on solids and share one normal: that normal and the
  // smallest n . s over its samples s (a point q with q . n below that by more than
  // behind_m is behind all of them); else zero.
  std::vector<Eigen::Vector3f> bucket_normal;
  std::vector<float> bucket_plane_min;
  std::vector<Eigen::Vector3f> points;         // samples in bucket order
  std::vector<Eigen::Vector3f> normals;        // their normals
  std::vector<std::uint8_t> on_solid;          // their SurfaceSamples::on_solid flags
  std::vector<std::uint32_t> original;         // cell order -> SurfaceSamples order
  float min2 = 0.0f;                           // smallest tolerance, squared
  float max2 = 0.0f;                           // largest tolerance, squared

  static constexpr int kBits = 21;
  static constexpr std::int64_t kMaxIndex = (std::int64_t{1} << kBits) - 1;
  static std::uint64_t Key(std::int64_t x, std::int64_t y, std::int64_t z) {
    return (static_cast<std::uint64_t>(z) << (2 * kBits)) | (static_cast<std::uint64_t>(y) << kBits) |
           static_cast<std::uint64_t>(x);
  }
  std::int64_t Index(float v, int axis) const {
    return static_cast<std::int64_t>(std::floor((v - origin[axis]) / cell_m));
  }
};

CoverageScorer::CoverageScorer(const SurfaceSamples& samples, const CoverageOptions& options)
    : options_(options) {
  options_.Validate();
  const std::size_t n = samples.points.size();
  if (samples.normals.size() != n || (!samples.triangles.empty() && samples.triangles.size() != n) ||
      (!samples.on_solid.empty() && samples.on_solid.size() != n))
    throw std::invalid_argument("coverage: samples have " + std::to_string(n) + " points but " +
                                std::to_string(samples.normals.size()) + " normals, " +
                                std::to_string(samples.triangles.size()) + " triangles and " +
                                std::to_string(samples.on_solid.size()) + " on_solid flags");
  auto layout = std::make_shared<Layout>();
  Layout& L = *layout;
  const double tmin = options_.MinToleranceM(), tmax = options_.MaxToleranceM();
  L.min2 = static_cast<float>(tmin * tmin);
  L.max2 = static_cast<float>(tmax * tmax);
  L.cell_m = static_cast<float>(std::max(tmax, 0.01));
  Eigen::AlignedBox3f bounds;
  for (std::size_t i = 0; i < samples.points.size(); ++i) {
    if (!samples.points[i].allFinite())
      throw std::invalid_argument("coverage: sample " + std::to_string(i) + " is not finite");
    bounds.extend(samples.points[i]);
  }
  if (!bounds.isEmpty()) {
    L.origin = bounds.min() - Eigen::Vector3f::Constant(L.cell_m);
    L.reach = bounds;
    L.reach.min() -= Eigen::Vector3f::Constant(static_cast<float>(tmax));
    L.reach.max() += Eigen::Vector3f::Constant(static_cast<float>(tmax));
    for (int a = 0; a < 3; ++a)
      if (L.Index(bounds.max()[a], a) + 1 >= Layout::kMaxIndex)
        throw std::invalid_argument(
            "coverage: the samples span too many cells of the largest tolerance (" +
            std::to_string(tmax) + " m) along axis " + std::to_string(a));
  }
  // Sort samples by cell, then by the class of their normal.
  auto normal_class = [&](std::size_t i) -> std::uint32_t {
    if (samples.on_solid.empty() || !samples.on_solid[i]) return 6;
    const Eigen::Vector3f& v = samples.normals[i];
    int axis = 0;
    v.cwiseAbs().maxCoeff(&axis);
    return static_cast<std::uint32_t>(2 * axis + (v[axis] < 0 ? 1 : 0));
  };
  struct Keyed {
    std::uint64_t key;
    std::uint32_t cls, index;
    bool operator<(const Keyed& o) const {
      return key != o.key ? key < o.key : cls != o.cls ? cls < o.cls : index < o.index;
    }
  };
  std::vector<Keyed> keyed(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = samples.points[i];
    keyed[i] = {Layout::Key(L.Index(p.x(), 0), L.Index(p.y(), 1), L.Index(p.z(), 2)),
                normal_class(i), static_cast<std::uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  L.points.resize(n);
  L.normals.resize(n);
  L.on_solid.assign(n, 0);
  L.original.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t src = keyed[i].index;
    const bool new_cell = i == 0 || keyed[i].key != keyed[i - 1].key;
    if (new_cell || keyed[i].cls != keyed[i - 1].cls) {
      if (new_cell)
        L.first_bucket_of_cell.emplace(keyed[i].key, static_cast<std::uint32_t>(L.bucket_cell.size()));
      L.bucket_cell.push_back(keyed[i].key);
      L.bucket_begin.push_back(static_cast<std::uint32_t>(i));
      L.bucket_box.emplace_back();
      L.bucket_normal.push_back(keyed[i].cls < 6 ? samples.normals[src] : Eigen::Vector3f::Zero());
      L.bucket_plane_min.push_back(std::numeric_limits<float>::infinity());
    }
    L.points[i] = samples.points[src];
    L.normals[i] = samples.normals[src];
    if (!samples.on_solid.empty()) L.on_solid[i] = samples.on_solid[src];
    L.original[i] = src;
    L.bucket_box.back().extend(L.points[i]);
    Eigen::Vector3f& bn = L.bucket_normal.back();
    if (bn != Eigen::Vector3f::Zero()) {
      if (L.normals[i] != bn) {
        bn = Eigen::Vector3f::Zero();  // normals differ: no plane test for this bucket
      } else {
        L.bucket_plane_min.back() = std::min(L.bucket_plane_min.back(), bn.dot(L.points[i]));
      }
    }
  }
  L.bucket_begin.push_back(static_cast<std::uint32_t>(n));
  best2_.assign(n, std::numeric_limits<float>::infinity());
  bucket_worst2_.assign(L.bucket_cell.size(), std::numeric_limits<float>::infinity());
  layout_ = std::move(layout);
}

std::size_t CoverageScorer::num_samples() const { return best2_.size(); }

void CoverageScorer::AddPoints(const Cloud& points_world) {
  AddPointsImpl(points_world.size(), [&](std::size_t i) {
    const pcl::PointXYZ& q = points_world[i];
    return Eigen::Vector3f(q.x, q.y, q.z);
  });
}

void CoverageScorer::AddPoints(const std::vector<Eigen::Vector3f>& points_world) {
  AddPointsImpl(points_world.size(), [&](std::size_t i) { return points_world[i]; });
}

namespace {
// Squared distance from a point to an axis-aligned box (0 inside).
inline float BoxDistance2(const Eigen::AlignedBox3f& b, const Eigen::Vector3f& p) {
  float d2 = 0.0f;
  for (int a = 0; a < 3; ++a) {
    const float lo = b.min()[a] - p[a], hi = p[a] - b.max()[a];
    const float d = std::max({lo, hi, 0.0f});
    d2 += d * d;
  }
  return d2;
}
inline float BoxBoxDistance2(const Eigen::AlignedBox3f& a, const Eigen::AlignedBox3f& b) {
  float d2 = 0.0f;
  for (int k = 0; k < 3; ++k) {
    const float d = std::max({a.min()[k] - b.max()[k], b.min()[k] - a.max()[k], 0.0f});
    d2 += d * d;
  }
  return d2;
}
}  // namespace

template <typename PointAt>
void CoverageScorer::AddPointsImpl(std::size_t count, const PointAt& point_at) {
  const Layout& L = *layout_;
  if (L.bucket_cell.empty()) {
    for (std::size_t i = 0; i < count; ++i) points_added_ += point_at(i).allFinite() ? 1 : 0;
    return;
  }
  struct Keyed {
    std::uint64_t key;
    Eigen::Vector3f p;
  };
  std::vector<Keyed> pts;
  pts.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const Eigen::Vector3f p = point_at(i);
    if (!p.allFinite()) continue;
    ++points_added_;
    if (!L.reach.contains(p)) continue;  // farther than the largest tolerance from all
    pts.push_back({Layout::Key(L.Index(p.x(), 0), L.Index(p.y(), 1), L.Index(p.z(), 2)), p});
  }
  std::sort(pts.begin(), pts.end(), [](const Keyed& a, const Keyed& b) { return a.key < b.key; });
  const float min2 = L.min2, max2 = L.max2;
  const float behind = -static_cast<float>(options_.behind_m);
  const std::uint64_t mask = (std::uint64_t{1} << Layout::kBits) - 1;
  for (std::size_t g0 = 0; g0 < pts.size();) {
    std::size_t g1 = g0 + 1;
    while (g1 < pts.size() && pts[g1].key == pts[g0].key) ++g1;
    Eigen::AlignedBox3f group;
    for (std::size_t i = g0; i < g1; ++i) group.extend(pts[i].p);
    const Eigen::Vector3f centre = group.center(), half = 0.5f * group.sizes();
    // The largest (q - s) . n over the group's points q.
    auto front_m = [&](const Eigen::Vector3f& s, const Eigen::Vector3f& n) {
      return (centre - s).dot(n) + half.dot(n.cwiseAbs());
    };
    const std::uint64_t key = pts[g0].key;
    const auto x = static_cast<std::int64_t>(key & mask);
    const auto y = static_cast<std::int64_t>((key >> Layout::kBits) & mask);
    const auto z = static_cast<std::int64_t>(key >> (2 * Layout::kBits));
    for (std::int64_t dz = -1; dz <= 1; ++dz)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          // Samples start one cell in from the origin, so neighbour indices stay >= 0
          // wherever samples are; indices out of range name no cell.
          if (x + dx < 0 || y + dy < 0 || z + dz < 0) continue;
          const std::uint64_t cell = Layout::Key(x + dx, y + dy, z + dz);
          const auto it = L.first_bucket_of_cell.find(cell);
          if (it == L.first_bucket_of_cell.end()) continue;
          for (std::uint32_t c = it->second; c < L.bucket_cell.size() && L.bucket_cell[c] == cell; ++c) {
            float& worst = bucket_worst2_[c];
            if (worst <= min2) continue;  // every sample of the bucket is final
            const float bucket_d2 = BoxBoxDistance2(group, L.bucket_box[c]);
            if (bucket_d2 > max2 || bucket_d2 >= worst) continue;
            const Eigen::Vector3f& bn = L.bucket_normal[c];
            if (bn != Eigen::Vector3f::Zero() &&
                centre.dot(bn) + half.dot(bn.cwiseAbs()) - L.bucket_plane_min[c] < behind)
              continue;  // the whole group lies behind the bucket's faces
            float new_worst = 0.0f;
            for (std::uint32_t s = L.bucket_begin[c]; s < L.bucket_begin[c + 1]; ++s) {
              float b = best2_[s];
              if (b > min2) {
                const Eigen::Vector3f& q = L.points[s];
                const Eigen::Vector3f& nq = L.normals[s];
                const bool one_sided = L.on_solid[s] != 0;
                const float d2g = BoxDistance2(group, q);
                if (d2g <= max2 && d2g < b && (!one_sided || front_m(q, nq) >= behind)) {
                  for (std::size_t i = g0; i < g1; ++i) {
                    const Eigen::Vector3f d = pts[i].p - q;
                    const float d2 = d.squaredNorm();
                    if (d2 < b && (!one_sided || d.dot(nq) >= behind)) {
                      b = d2;
                      if (b <= min2) break;
                    }
                  }
                  best2_[s] = b;
                }
              }
              new_worst = std::max(new_worst, b);
            }
            worst = new_worst;
          }
        }
    g0 = g1;
  }
}

void CoverageScorer::MergeFrom(const CoverageScorer& other) {
  const Layout& a = *layout_;
  const Layout& b = *other.layout_;
  const bool same = other.layout_ == layout_ ||
                    (a.points == b.points && a.normals == b.normals && a.on_solid == b.on_solid &&
                     a.original == b.original && a.min2 == b.min2 && a.max2 == b.max2 &&
                     options_.behind_m == other.options_.behind_m);
  if (!same)
    throw std::invalid_argument("coverage: MergeFrom needs a scorer of the same samples and options");
  for (std::size_t s = 0; s < best2_.size(); ++s) best2_[s] = std::min(best2_[s], other.best2_[s]);
  for (std::size_t c = 0; c + 1 < layout_->bucket_begin.size(); ++c) {
    float w = 0.0f;
    for (std::uint32_t s = layout_->bucket_begin[c]; s < layout_->bucket_begin[c + 1]; ++s)
      w = std::max(w, best2_[s]);
    bucket_worst2_[c] = w;
  }
  points_added_ += other.points_added_;
}

float CoverageScorer::ToleranceSquared(double tolerance_m) const {
  const double lo = options_.MinToleranceM(), hi = options_.MaxToleranceM();
  if (!(tolerance_m >= lo * (1 - 1e-9) && tolerance_m <= hi * (1 + 1e-9)))
    throw std::invalid_argument("coverage: tolerance " + std::to_string(tolerance_m) +
                                " m is outside the scored range [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "] m");
  return static_cast<float>(tolerance_m * tolerance_m);
}

double CoverageScorer::CoverageAt(double tolerance_m) const {
  const float t2 = ToleranceSquared(tolerance_m);
  if (best2_.empty()) return 0.0;
  std::size_t n = 0;
  for (float b : best2_) n += b <= t2 ? 1 : 0;
  return static_cast<double>(n) / static_cast<double>(best2_.size());
}

double CoverageScorer::Coverage() const { return CoverageAt(options_.tolerance_m); }

std::vector<std::pair<double, double>> CoverageScorer::Curve() const {
  std::vector<double> t = options_.curve_tolerances_m;
  std::sort(t.begin(), t.end());
  std::vector<std::pair<double, double>> curve;
  for (double v : t) curve.emplace_back(v, CoverageAt(v));
  return curve;
}

std::vector<std::uint8_t> CoverageScorer::CoveredAt(double tolerance_m) const {
  const float t2 = ToleranceSquared(tolerance_m);
  std::vector<std::uint8_t> covered(best2_.size(), 0);
  for (std::size_t s = 0; s < best2_.size(); ++s)
    covered[layout_->original[s]] = best2_[s] <= t2 ? 1 : 0;
  return covered;
}

std::vector<std::uint8_t> CoverageScorer::Covered() const { return CoveredAt(options_.tolerance_m); }

std::vector<RoomCoverage> CoverageByRoom(const std::vector<TrueRoom>& rooms,
                                         const SurfaceSamples& samples,
                                         const std::vector<std::uint8_t>& covered,
                                         const std::vector<std::uint8_t>& seeable,
                                         double wall_height_m) {
  if (covered.size() != samples.size() || (!seeable.empty() && seeable.size() != samples.size()))
    throw std::invalid_argument("CoverageByRoom: per-sample flags do not match the samples");
  std::vector<RoomCoverage> out(rooms.size());
  std::vector<int> hits(rooms.size(), 0), seen_hits(rooms.size(), 0);
  for (std::size_t r = 0; r < rooms.size(); ++r) {
    out[r].room = r;
    out[r].name = rooms[r].name;
    if (!seeable.empty()) out[r].seeable = 0;
  }
  constexpr double kInto = 0.05;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Eigen::Vector3d p = (samples.points[i] + kInto * samples.normals[i]).cast<double>();
    if (p.z() < 0.0 || p.z() > wall_height_m) continue;
    for (std::size_t r = 0; r < rooms.size(); ++r) {
      if (!PointInRing(rooms[r].polygon, p.head<2>())) continue;
      ++out[r].samples;
      hits[r] += covered[i] != 0;
      if (!seeable.empty() && seeable[i]) {
        ++out[r].seeable;
        seen_hits[r] += covered[i] != 0;
      }
      break;
    }
  }
  std::vector<RoomCoverage> kept;
  for (std::size_t r = 0; r < rooms.size(); ++r) {
    if (out[r].samples == 0) continue;
    out[r].coverage = double(hits[r]) / out[r].samples;
    if (out[r].seeable > 0) out[r].of_oracle = double(seen_hits[r]) / out[r].seeable;
    kept.push_back(out[r]);
  }
  std::stable_sort(kept.begin(), kept.end(), [](const RoomCoverage& a, const RoomCoverage& b) {
    const double ka = a.of_oracle >= 0 ? a.of_oracle : a.coverage;
    const double kb = b.of_oracle >= 0 ? b.of_oracle : b.coverage;
    return ka < kb;
  });
  return kept;
}

}  // namespace roomex::sim

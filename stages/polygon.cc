#include "stages/polygon.h"

#include "stages/types.h"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace roomex {
namespace {
using K = CGAL::Exact_predicates_exact_constructions_kernel;
using CgalPolygon = CGAL::Polygon_2<K>;
using CgalPolygonWithHoles = CGAL::Polygon_with_holes_2<K>;
using CgalPolygonSet = CGAL::Polygon_set_2<K>;

double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

int Orientation(const Vec2& a, const Vec2& b, const Vec2& c) {
  const double v = Cross(b - a, c - a);
  const double scale = (b - a).norm() * (c - a).norm();
  if (std::abs(v) <= 1e-12 * std::max(scale, 1e-12)) return 0;
  return v > 0 ? 1 : -1;
}

bool OnSegment(const Vec2& a, const Vec2& b, const Vec2& p) {
  return std::min(a.x(), b.x()) - 1e-12 <= p.x() && p.x() <= std::max(a.x(), b.x()) + 1e-12 &&
         std::min(a.y(), b.y()) - 1e-12 <= p.y() && p.y() <= std::max(a.y(), b.y()) + 1e-12;
}

bool SegmentsIntersect(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2) {
  const int o1 = Orientation(p1, p2, q1), o2 = Orientation(p1, p2, q2);
  const int o3 = Orientation(q1, q2, p1), o4 = Orientation(q1, q2, p2);
  if (o1 != o2 && o3 != o4) return true;
  if (o1 == 0 && OnSegment(p1, p2, q1)) return true;
  if (o2 == 0 && OnSegment(p1, p2, q2)) return true;
  if (o3 == 0 && OnSegment(q1, q2, p1)) return true;
  if (o4 == 0 && OnSegment(q1, q2, p2)) return true;
  return false;
}

double PointSegmentDistance(const Vec2& p, const Segment2& s) {
  const Vec2 d = s.b - s.a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - s.a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (s.a + t * d - p).norm();
}

Vec2 ToVec(const K::Point_2& p) { return {CGAL::to_double(p.x()), CGAL::to_double(p.y())}; }

Ring2 ToRing(const CgalPolygon& poly) {
  Ring2 r;
  r.reserve(poly.size());
  for (auto it = poly.vertices_begin(); it != poly.vertices_end(); ++it) r.push_back(ToVec(*it));
  return r;
}

// Real edges of all measurement polygons so far, hashed by the cells they cross so that
// an edge of EP can be traced back to the edge it lies on.
class EdgeIndex {
 public:
  void Add(const Segment2& s) {
    const int id = static_cast<int>(edges_.size());
    edges_.push_back(s);
    const int steps = static_cast<int>(std::ceil(s.length() / (0.5 * kCell))) + 1;
    for (int i = 0; i <= steps; ++i) {
      const Vec2 p = s.a + (s.b - s.a) * (static_cast<double>(i) / steps);
      auto& bucket = cells_[Key(p)];
      if (bucket.empty() || bucket.back() != id) bucket.push_back(id);
    }
  }
  // True if segment (p, q) lies on one of the stored edges.
  bool Covers(const Vec2& p, const Vec2& q) const {
    // Edges are hashed at samples half a cell apart, so an edge that cuts the corner of
    // a cell may be missing from it: look in the cells around the midpoint too.
    const Vec2 m = 0.5 * (p + q);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        auto it = cells_.find(Key(m + kCell * Vec2(dx, dy)));
        if (it == cells_.end()) continue;
        for (int id : it->second) {
          const Segment2& e = edges_[id];
          if (PointSegmentDistance(p, e) < kEps && PointSegmentDistance(q, e) < kEps &&
              PointSegmentDistance(m, e) < kEps)
            return true;
        }
      }
    return false;
  }
  int size() const { return static_cast<int>(edges_.size()); }

 private:
  static constexpr double kCell = 0.5;
  static constexpr double kEps = 1e-6;
  static std::int64_t Key(const Vec2& p) {
    const auto ix = static_cast<std::int64_t>(std::floor(p.x() / kCell));
    const auto iy = static_cast<std::int64_t>(std::floor(p.y() / kCell));
    return (ix << 32) ^ (iy & 0xffffffff);
  }
  std::vector<Segment2> edges_;
  std::unordered_map<std::int64_t, std::vector<int>> cells_;
};
}  // namespace

std::vector<Segment2> MeasurementPolygon::RealEdges() const {
  std::vector<Segment2> out;
  for (std::size_t i = 0; i < vertices.size(); ++i)
    if (kinds[i] == EdgeKind::kReal) out.push_back({vertices[i], vertices[(i + 1) % vertices.size()]});
  return out;
}

std::vector<Segment2> MeasurementPolygon::JumpEdges() const {
  std::vector<Segment2> out;
  for (std::size_t i = 0; i < vertices.size(); ++i)
    if (kinds[i] == EdgeKind::kJump) out.push_back({vertices[i], vertices[(i + 1) % vertices.size()]});
  return out;
}

void PolygonOptions::Validate() const {
  RequireOption(corner_join_m >= 0.0 && corner_join_m < 2.0, "polygon.corner_join_m", "must be in [0, 2)");
  RequireOption(min_jump_edge_m > 0.0, "polygon.min_jump_edge_m", "must be > 0");
  RequireOption(min_area_m2 > 0.0, "polygon.min_area_m2", "must be > 0");
}

double SignedArea(const Ring2& ring) {
  double a = 0;
  for (std::size_t i = 0; i < ring.size(); ++i) a += Cross(ring[i], ring[(i + 1) % ring.size()]);
  return 0.5 * a;
}

RingCheck CheckRing(const Ring2& ring, double min_area_m2) {
  RingCheck c;
  auto fail = [&](RingCheck::Problem p, const std::string& m) {
    c.problem = p;
    c.message = m;
    return c;
  };
  if (ring.size() < 3)
    return fail(RingCheck::Problem::kTooFewVertices,
                "polygon has " + std::to_string(ring.size()) + " vertices, needs at least 3");
  for (std::size_t i = 0; i < ring.size(); ++i)
    if (!ring[i].allFinite())
      return fail(RingCheck::Problem::kNonFinite,
                  "vertex " + std::to_string(i) + " is not finite");
  for (std::size_t i = 0; i < ring.size(); ++i)
    if ((ring[i] - ring[(i + 1) % ring.size()]).norm() < 1e-9)
      return fail(RingCheck::Problem::kRepeatedVertex,
                  "vertex " + std::to_string(i) + " repeats the next one");
  const double area = std::abs(SignedArea(ring));
  if (!(area >= min_area_m2)) {
    std::ostringstream os;
    os << "polygon area " << area << " m^2 is below " << min_area_m2 << " m^2 (degenerate)";
    return fail(RingCheck::Problem::kZeroArea, os.str());
  }
  // Simplicity: no two non-adjacent edges meet. O(n^2) with a bounding-box reject; the
  // rings here have at most a few thousand vertices.
  const std::size_t n = ring.size();
  std::vector<Eigen::AlignedBox2d> boxes(n);
  for (std::size_t i = 0; i < n; ++i) {
    boxes[i].extend(ring[i]);
    boxes[i].extend(ring[(i + 1) % n]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
      if (!boxes[i].intersects(boxes[j])) continue;
      const Vec2 &a = ring[i], &b = ring[(i + 1) % n], &p = ring[j], &q = ring[(j + 1) % n];
      if (adjacent) {
        // Adjacent edges share one vertex; they may not fold back over each other.
        const Vec2 shared = (j == i + 1) ? b : a;
        const Vec2 u = ((j == i + 1) ? a : b) - shared;
        const Vec2 v = ((j == i + 1) ? q : p) - shared;
        if (std::abs(Cross(u, v)) <= 1e-12 * u.norm() * v.norm() && u.dot(v) > 0)
          return fail(RingCheck::Problem::kSelfIntersecting,
                      "edges " + std::to_string(i) + " and " + std::to_string(j) + " overlap");
        continue;
      }
      if (SegmentsIntersect(a, b, p, q))
        return fail(RingCheck::Problem::kSelfIntersecting,
                    "edges " + std::to_string(i) + " and " + std::to_string(j) + " intersect");
    }
  }
  return c;
}

MeasurementPolygon BuildMeasurementPolygon(const RangeProfile& profile, const Segments& segs,
                                           const PolygonOptions& options) {
  MeasurementPolygon mp;
  mp.origin_world = profile.origin_world;
  const int n = profile.size();
  if (n == 0) return mp;
  // Which directions a segment covers, and where each segment starts.
  std::vector<int> starts(n, -1);
  std::vector<char> covered(n, 0);
  for (std::size_t s = 0; s < segs.lines.size(); ++s) {
    const LineSegment& l = segs.lines[s];
    starts[l.first_k] = static_cast<int>(s);
    for (int k = l.first_k;; k = (k + 1) % n) {
      covered[k] = 1;
      if (k == l.last_k) break;
    }
  }
  // Vertices in angular order, each tagged with its direction and whether the edge that
  // leaves it is a segment.
  struct V {
    Vec2 p;
    int k;
    bool segment_start;
  };
  std::vector<V> vs;
  for (int k = 0; k < n; ++k) {
    if (starts[k] >= 0) {
      const LineSegment& l = segs.lines[starts[k]];
      vs.push_back({l.seg.a, l.first_k, true});
      vs.push_back({l.seg.b, l.last_k, false});
    } else if (!covered[k] && profile.Valid(k) && options.keep_unsegmented_points) {
      vs.push_back({profile.PointWorld(k), k, false});
    }
  }
  if (vs.size() < 3) return mp;
  // A gap of half a turn or more between two vertices would fold the polygon over the
  // scanner: go through the scanner's own position instead.
  const double step = 2 * kPi / n;
  for (std::size_t i = 0; i < vs.size(); ++i) {
    const V& a = vs[i];
    const V& b = vs[(i + 1) % vs.size()];
    int dk = (b.k - a.k + n) % n;
    if (vs.size() == 1) dk = n;
    mp.vertices.push_back(a.p);
    EdgeKind kind;
    if (a.segment_start)
      kind = EdgeKind::kReal;
    else
      kind = (a.p - b.p).norm() <= options.corner_join_m ? EdgeKind::kReal : EdgeKind::kJump;
    mp.kinds.push_back(kind);
    if (dk * step >= kPi - 1e-9 && !a.segment_start) {
      mp.kinds.back() = EdgeKind::kJump;
      mp.vertices.push_back(profile.origin_world);
      mp.kinds.push_back(EdgeKind::kJump);
    }
  }
  // Drop vertices that repeat their successor (two segments ending on one point).
  Ring2 v2;
  std::vector<EdgeKind> k2;
  for (std::size_t i = 0; i < mp.vertices.size(); ++i) {
    const Vec2& next = mp.vertices[(i + 1) % mp.vertices.size()];
    if ((mp.vertices[i] - next).norm() < 1e-7) continue;
    v2.push_back(mp.vertices[i]);
    k2.push_back(mp.kinds[i]);
  }
  mp.vertices = std::move(v2);
  mp.kinds = std::move(k2);
  return mp;
}

struct ExplorationPolygon::Impl {
  PolygonOptions options;
  CgalPolygonSet set;
  EdgeIndex real_edges;
  // Cached boundary, rebuilt after every union.
  std::vector<PolygonWithHoles2> regions;
  std::vector<std::pair<Segment2, EdgeKind>> boundary;
  double area_m2 = 0.0;

  void Refresh() {
    regions.clear();
    boundary.clear();
    area_m2 = 0.0;
    std::vector<CgalPolygonWithHoles> pwhs;
    set.polygons_with_holes(std::back_inserter(pwhs));
    for (const auto& pwh : pwhs) {
      PolygonWithHoles2 r;
      r.outer = ToRing(pwh.outer_boundary());
      area_m2 += CGAL::to_double(pwh.outer_boundary().area());
      for (auto h = pwh.holes_begin(); h != pwh.holes_end(); ++h) {
        r.holes.push_back(ToRing(*h));
        area_m2 += CGAL::to_double(h->area());  // negative: holes are clockwise
      }
      regions.push_back(std::move(r));
    }
    for (const auto& r : regions) {
      AddRing(r.outer);
      for (const auto& h : r.holes) AddRing(h);
    }
  }
  void AddRing(const Ring2& ring) {
    for (std::size_t i = 0; i < ring.size(); ++i) {
      const Vec2& a = ring[i];
      const Vec2& b = ring[(i + 1) % ring.size()];
      boundary.push_back({{a, b}, real_edges.Covers(a, b) ? EdgeKind::kReal : EdgeKind::kJump});
    }
  }
};

ExplorationPolygon::ExplorationPolygon(const PolygonOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.Validate();
  impl_->options = options;
}
ExplorationPolygon::~ExplorationPolygon() = default;
ExplorationPolygon::ExplorationPolygon(ExplorationPolygon&&) noexcept = default;
ExplorationPolygon& ExplorationPolygon::operator=(ExplorationPolygon&&) noexcept = default;

StageStatus ExplorationPolygon::Add(const MeasurementPolygon& p, std::string* error) {
  const RingCheck check = CheckRing(p.vertices, impl_->options.min_area_m2);
  if (!check.ok()) {
    if (error) *error = "measurement polygon rejected: " + check.message;
    return StageStatus::kInvalidInput;
  }
  if (p.kinds.size() != p.vertices.size()) {
    if (error) *error = "measurement polygon rejected: one edge kind per vertex expected";
    return StageStatus::kInvalidInput;
  }
  CgalPolygon poly;
  for (const Vec2& v : p.vertices) poly.push_back(K::Point_2(v.x(), v.y()));
  if (poly.orientation() == CGAL::CLOCKWISE) poly.reverse_orientation();
  impl_->set.join(poly);
  for (const Segment2& e : p.RealEdges()) impl_->real_edges.Add(e);
  impl_->Refresh();
  return StageStatus::kOk;
}

bool ExplorationPolygon::empty() const { return impl_->regions.empty(); }
double ExplorationPolygon::AreaM2() const { return impl_->area_m2; }
std::vector<PolygonWithHoles2> ExplorationPolygon::Regions() const { return impl_->regions; }
std::vector<std::pair<Segment2, EdgeKind>> ExplorationPolygon::BoundaryEdges() const {
  return impl_->boundary;
}
int ExplorationPolygon::num_real_edges() const { return impl_->real_edges.size(); }

bool ExplorationPolygon::Contains(const Vec2& p) const {
  return impl_->set.oriented_side(K::Point_2(p.x(), p.y())) == CGAL::ON_POSITIVE_SIDE;
}

double ExplorationPolygon::IntersectionAreaM2(const Ring2& ring) const {
  if (!CheckRing(ring, 1e-9).ok()) return 0.0;
  CgalPolygon poly;
  for (const Vec2& v : ring) poly.push_back(K::Point_2(v.x(), v.y()));
  if (poly.orientation() == CGAL::CLOCKWISE) poly.reverse_orientation();
  CgalPolygonSet s = impl_->set;
  s.intersection(poly);
  std::vector<CgalPolygonWithHoles> pwhs;
  s.polygons_with_holes(std::back_inserter(pwhs));
  double area = 0.0;
  for (const auto& pwh : pwhs) {
    area += CGAL::to_double(pwh.outer_boundary().area());
    for (auto h = pwh.holes_begin(); h != pwh.holes_end(); ++h) area += CGAL::to_double(h->area());
  }
  return area;
}

std::vector<JumpEdge> ExplorationPolygon::JumpEdges() const {
  std::vector<JumpEdge> out;
  auto collect_ring = [&](const Ring2& ring) {
    const std::size_t n = ring.size();
    std::vector<char> jump(n);
    for (std::size_t i = 0; i < n; ++i)
      jump[i] = !impl_->real_edges.Covers(ring[i], ring[(i + 1) % n]);
    // Start after a real edge (or a bend) so merged chains do not straddle index 0.
    auto collinear = [&](std::size_t i, std::size_t j) {  // edge i then edge j
      const Vec2 u = ring[(i + 1) % n] - ring[i];
      const Vec2 v = ring[(j + 1) % n] - ring[j];
      return std::abs(Cross(u, v)) <= 1e-3 * u.norm() * v.norm() && u.dot(v) > 0;
    };
    std::size_t start = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t prev = (i + n - 1) % n;
      if (!jump[i] || !jump[prev] || !collinear(prev, i)) {
        start = i;
        break;
      }
    }
    for (std::size_t c = 0; c < n;) {
      const std::size_t i = (start + c) % n;
      if (!jump[i]) {
        ++c;
        continue;
      }
      Vec2 a = ring[i], b = ring[(i + 1) % n];
      std::size_t last = i;
      ++c;
      while (c < n) {
        const std::size_t j = (start + c) % n;
        if (!jump[j] || !collinear(last, j)) break;
        b = ring[(j + 1) % n];
        last = j;
        ++c;
      }
      if ((b - a).norm() >= impl_->options.min_jump_edge_m) out.push_back({{a, b}});
    }
  };
  for (const auto& r : impl_->regions) {
    collect_ring(r.outer);
    for (const auto& h : r.holes) collect_ring(h);
  }
  return out;
}

}  // namespace roomex

#include "stages/polygon.h"

#include "stages/types.h"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace roomex {
namespace {
using K = CGAL::Exact_predicates_exact_constructions_kernel;
using CgalPolygon = CGAL::Polygon_2<K>;
using CgalPolygonWithHoles = CGAL::Polygon_with_holes_2<K>;
using CgalPolygonSet = CGAL::Polygon_set_2<K>;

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

Vec2 ToVec(const K::Point_2& p) { return {CGAL::to_double(p.x()), CGAL::to_double(p.y())}; }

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
    return CellKey(ix, iy);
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
  RequireOption(jump_chain_turn_deg >= 0.0 && jump_chain_turn_deg < 90.0, "polygon.jump_chain_turn_deg",
                "must be in [0, 90)");
  RequireOption(min_area_m2 > 0.0, "polygon.min_area_m2", "must be > 0");
  RequireOption(tile_m == 0.0 || (tile_m >= 1.0 && tile_m <= 1000.0), "polygon.tile_m",
                "must be 0 (one piece) or in [1, 1000]");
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

namespace {
// Bounds of one Add: a vertex farther out than this, or a polygon over more tiles, is
// refused (a far outlier must not make the union allocate the plane).
constexpr double kMaxCoordM = 1e6;
constexpr long long kMaxTilesPerPolygon = 4096;

enum Side { kWest = 0, kEast = 1, kSouth = 2, kNorth = 3 };

struct Interval {
  double lo, hi;
};

using TileKey = std::pair<std::int64_t, std::int64_t>;
using KindedEdges = std::vector<std::pair<Segment2, EdgeKind>>;

// EP ∩ one tile, with its boundary split into the edges off the tile's sides (EP's own
// boundary) and the edges on them (EP's boundary only where the neighbour tile has
// nothing on the other side).
struct Tile {
  CgalPolygonSet set;
  std::vector<PolygonWithHoles2> regions;
  double area_m2 = 0.0;
  KindedEdges inner;
  std::array<std::vector<Interval>, 4> sides;  // along y for west/east, along x for south/north
};

// Parts of the intervals `from` that `minus` does not cover.
std::vector<Interval> Subtract(const std::vector<Interval>& from, std::vector<Interval> minus) {
  std::sort(minus.begin(), minus.end(), [](const Interval& a, const Interval& b) { return a.lo < b.lo; });
  std::vector<Interval> out;
  for (const Interval& f : from) {
    double cur = f.lo;
    for (const Interval& m : minus) {
      if (m.hi <= cur) continue;
      if (m.lo >= f.hi) break;
      if (m.lo > cur) out.push_back({cur, m.lo});
      cur = std::max(cur, m.hi);
      if (cur >= f.hi) break;
    }
    if (cur < f.hi) out.push_back({cur, f.hi});
  }
  return out;
}
}  // namespace

struct ExplorationPolygon::Impl {
  PolygonOptions options;
  EdgeIndex real_edges;
  std::map<TileKey, Tile> tiles;
  // EP's boundary on the tile grid's lines: [0] the east side of tile k, [1] its north side.
  std::map<TileKey, std::array<KindedEdges, 2>> seams;
  double area_m2 = 0.0;

  bool tiled() const { return options.tile_m > 0.0; }
  double T() const { return options.tile_m; }
  std::int64_t Index(double v) const { return static_cast<std::int64_t>(std::floor(v / T())); }
  CgalPolygon Square(const TileKey& k) const {
    const double x0 = k.first * T(), y0 = k.second * T(), x1 = x0 + T(), y1 = y0 + T();
    CgalPolygon sq;
    sq.push_back(K::Point_2(x0, y0));
    sq.push_back(K::Point_2(x1, y0));
    sq.push_back(K::Point_2(x1, y1));
    sq.push_back(K::Point_2(x0, y1));
    return sq;
  }

  // Rebuilds a tile's regions, area and boundary edges from its CGAL set. A vertex on a
  // tile line gets the line's coordinate and the exact value of the other one rounded, so
  // that the tiles on both sides of the line agree on it to the bit.
  void RefreshTile(const TileKey& k, Tile* t) {
    area_m2 -= t->area_m2;
    t->area_m2 = 0.0;
    t->regions.clear();
    t->inner.clear();
    for (auto& side : t->sides) side.clear();
    const double x0 = k.first * T(), y0 = k.second * T(), x1 = x0 + T(), y1 = y0 + T();
    const K::FT fx0(x0), fx1(x1), fy0(y0), fy1(y1);
    auto ring_of = [&](const CgalPolygon& poly) {
      Ring2 ring;
      std::vector<unsigned> on;
      ring.reserve(poly.size());
      for (auto it = poly.vertices_begin(); it != poly.vertices_end(); ++it) {
        unsigned m = 0;
        if (tiled()) {
          if (it->x() == fx0) m |= 1u << kWest;
          if (it->x() == fx1) m |= 1u << kEast;
          if (it->y() == fy0) m |= 1u << kSouth;
          if (it->y() == fy1) m |= 1u << kNorth;
        }
        Vec2 v = ToVec(*it);
        if (m != 0) {
          v = {m & (1u << kWest)    ? x0
               : m & (1u << kEast)  ? x1
                                    : CGAL::to_double(CGAL::exact(it->x())),
               m & (1u << kSouth)   ? y0
               : m & (1u << kNorth) ? y1
                                    : CGAL::to_double(CGAL::exact(it->y()))};
        }
        ring.push_back(v);
        on.push_back(m);
      }
      const std::size_t n = ring.size();
      for (std::size_t i = 0; i < n; ++i) {
        const Vec2& a = ring[i];
        const Vec2& b = ring[(i + 1) % n];
        const unsigned common = on[i] & on[(i + 1) % n];
        if (common != 0) {
          const int side = common & (1u << kWest)    ? kWest
                           : common & (1u << kEast)  ? kEast
                           : common & (1u << kSouth) ? kSouth
                                                     : kNorth;
          const bool along_y = side == kWest || side == kEast;
          const double u = along_y ? a.y() : a.x(), w = along_y ? b.y() : b.x();
          t->sides[side].push_back({std::min(u, w), std::max(u, w)});
        } else {
          t->inner.push_back({{a, b}, real_edges.Covers(a, b) ? EdgeKind::kReal : EdgeKind::kJump});
        }
      }
      return ring;
    };
    std::vector<CgalPolygonWithHoles> pwhs;
    t->set.polygons_with_holes(std::back_inserter(pwhs));
    for (const auto& pwh : pwhs) {
      PolygonWithHoles2 r;
      r.outer = ring_of(pwh.outer_boundary());
      t->area_m2 += CGAL::to_double(pwh.outer_boundary().area());
      for (auto h = pwh.holes_begin(); h != pwh.holes_end(); ++h) {
        r.holes.push_back(ring_of(*h));
        t->area_m2 += CGAL::to_double(h->area());  // negative: holes are clockwise
      }
      t->regions.push_back(std::move(r));
    }
    area_m2 += t->area_m2;
  }

  const std::vector<Interval>& SideOf(const TileKey& k, Side side) const {
    static const std::vector<Interval> kNone;
    const auto it = tiles.find(k);
    return it == tiles.end() ? kNone : it->second.sides[side];
  }

  // EP's boundary on the line between tile k and its east (axis 0) or north (axis 1)
  // neighbour: where exactly one of the two has edges on it. Directed with EP on the left.
  void RefreshSeam(const TileKey& k, int axis) {
    const TileKey n = axis == 0 ? TileKey{k.first + 1, k.second} : TileKey{k.first, k.second + 1};
    const auto& mine = SideOf(k, axis == 0 ? kEast : kNorth);
    const auto& theirs = SideOf(n, axis == 0 ? kWest : kSouth);
    const double line = (axis == 0 ? k.first + 1 : k.second + 1) * T();
    KindedEdges out;
    auto emit = [&](const Interval& iv, bool increasing) {
      if (iv.hi - iv.lo <= 1e-9) return;
      auto at = [&](double u) { return axis == 0 ? Vec2(line, u) : Vec2(u, line); };
      const Vec2 a = at(increasing ? iv.lo : iv.hi), b = at(increasing ? iv.hi : iv.lo);
      out.push_back({{a, b}, real_edges.Covers(a, b) ? EdgeKind::kReal : EdgeKind::kJump});
    };
    // Tile k lies west (south) of the line: its edges on it run north (west).
    for (const Interval& iv : Subtract(mine, theirs)) emit(iv, axis == 0);
    for (const Interval& iv : Subtract(theirs, mine)) emit(iv, axis != 0);
    if (out.empty()) {
      const auto it = seams.find(k);
      if (it != seams.end()) it->second[axis].clear();
      return;
    }
    seams[k][axis] = std::move(out);
  }

  template <typename F>
  void ForEachBoundaryEdge(F&& f) const {
    for (const auto& [key, t] : tiles)
      for (const auto& e : t.inner) f(e);
    for (const auto& [key, s] : seams)
      for (const auto& side : s)
        for (const auto& e : side) f(e);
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
  Eigen::AlignedBox2d box;
  for (const Vec2& v : p.vertices) {
    if (!(std::abs(v.x()) <= kMaxCoordM && std::abs(v.y()) <= kMaxCoordM)) {
      std::ostringstream m;
      m << "measurement polygon rejected: vertex (" << v.x() << ", " << v.y()
        << ") lies farther than " << kMaxCoordM << " m from the origin";
      if (error) *error = m.str();
      return StageStatus::kInvalidInput;
    }
    box.extend(v);
  }
  Impl& im = *impl_;
  TileKey lo{0, 0}, hi{0, 0};
  if (im.tiled()) {
    lo = {im.Index(box.min().x()), im.Index(box.min().y())};
    hi = {im.Index(box.max().x()), im.Index(box.max().y())};
    const long long count = (hi.first - lo.first + 1) * (hi.second - lo.second + 1);
    if (count > kMaxTilesPerPolygon) {
      std::ostringstream m;
      m << "measurement polygon rejected: it spans " << box.sizes().x() << " m x "
        << box.sizes().y() << " m, " << count << " tiles of polygon.tile_m = " << im.T()
        << " m (at most " << kMaxTilesPerPolygon << ")";
      if (error) *error = m.str();
      return StageStatus::kInvalidInput;
    }
  }
  CgalPolygon poly;
  for (const Vec2& v : p.vertices) poly.push_back(K::Point_2(v.x(), v.y()));
  if (poly.orientation() == CGAL::CLOCKWISE) poly.reverse_orientation();
  for (const Segment2& e : p.RealEdges()) im.real_edges.Add(e);

  std::vector<TileKey> touched;
  if (lo == hi) {
    im.tiles[lo].set.join(poly);  // within one tile (or untiled): no cut needed
    touched.push_back(lo);
  } else {
    for (std::int64_t i = lo.first; i <= hi.first; ++i)
      for (std::int64_t j = lo.second; j <= hi.second; ++j) {
        const TileKey k{i, j};
        CgalPolygonSet piece(im.Square(k));
        piece.intersection(poly);
        if (piece.is_empty()) continue;
        im.tiles[k].set.join(piece);
        touched.push_back(k);
      }
  }
  for (const TileKey& k : touched) im.RefreshTile(k, &im.tiles[k]);
  if (im.tiled()) {
    std::set<std::pair<TileKey, int>> seams;
    for (const TileKey& k : touched) {
      seams.insert({k, 0});
      seams.insert({k, 1});
      seams.insert({{k.first - 1, k.second}, 0});
      seams.insert({{k.first, k.second - 1}, 1});
    }
    for (const auto& [k, axis] : seams) im.RefreshSeam(k, axis);
  }
  return StageStatus::kOk;
}

bool ExplorationPolygon::empty() const {
  for (const auto& [key, t] : impl_->tiles)
    if (!t.regions.empty()) return false;
  return true;
}
double ExplorationPolygon::AreaM2() const { return impl_->area_m2; }
std::vector<PolygonWithHoles2> ExplorationPolygon::Regions() const {
  std::vector<PolygonWithHoles2> out;
  for (const auto& [key, t] : impl_->tiles) out.insert(out.end(), t.regions.begin(), t.regions.end());
  return out;
}
std::vector<std::pair<Segment2, EdgeKind>> ExplorationPolygon::BoundaryEdges() const {
  KindedEdges out;
  impl_->ForEachBoundaryEdge([&](const auto& e) { out.push_back(e); });
  return out;
}
int ExplorationPolygon::num_real_edges() const { return impl_->real_edges.size(); }

bool ExplorationPolygon::Contains(const Vec2& p) const {
  const Impl& im = *impl_;
  const K::Point_2 q(p.x(), p.y());
  if (!im.tiled()) {
    const auto it = im.tiles.find({0, 0});
    return it != im.tiles.end() && it->second.set.oriented_side(q) == CGAL::ON_POSITIVE_SIDE;
  }
  // p may lie on tile lines: ask every tile whose closed square holds it.
  const std::int64_t i = im.Index(p.x()), j = im.Index(p.y());
  int on_boundary = 0;
  for (std::int64_t di = -1; di <= 0; ++di)
    for (std::int64_t dj = -1; dj <= 0; ++dj) {
      const TileKey k{i + di, j + dj};
      const double x0 = k.first * im.T(), y0 = k.second * im.T();
      if (p.x() < x0 || p.x() > x0 + im.T() || p.y() < y0 || p.y() > y0 + im.T()) continue;
      const auto it = im.tiles.find(k);
      if (it == im.tiles.end()) continue;
      const CGAL::Oriented_side side = it->second.set.oriented_side(q);
      if (side == CGAL::ON_POSITIVE_SIDE) return true;
      if (side == CGAL::ON_ORIENTED_BOUNDARY) ++on_boundary;
    }
  if (on_boundary < 2) return false;
  // On a tile line, on the edge of two pieces: inside EP unless EP's boundary runs there.
  for (std::int64_t di = -1; di <= 0; ++di)
    for (std::int64_t dj = -1; dj <= 0; ++dj) {
      const auto it = im.seams.find({i + di, j + dj});
      if (it == im.seams.end()) continue;
      for (const auto& side : it->second)
        for (const auto& e : side)
          if (PointSegmentDistance(p, e.first) <= 1e-12) return false;
    }
  return true;
}

double ExplorationPolygon::IntersectionAreaM2(const Ring2& ring) const {
  if (!CheckRing(ring, 1e-9).ok()) return 0.0;
  const Impl& im = *impl_;
  CgalPolygon poly;
  Eigen::AlignedBox2d box;
  for (const Vec2& v : ring) {
    poly.push_back(K::Point_2(v.x(), v.y()));
    box.extend(v);
  }
  if (poly.orientation() == CGAL::CLOCKWISE) poly.reverse_orientation();
  double area = 0.0;
  auto add = [&](const Tile& t) {
    CgalPolygonSet s = t.set;
    s.intersection(poly);
    std::vector<CgalPolygonWithHoles> pwhs;
    s.polygons_with_holes(std::back_inserter(pwhs));
    for (const auto& pwh : pwhs) {
      area += CGAL::to_double(pwh.outer_boundary().area());
      for (auto h = pwh.holes_begin(); h != pwh.holes_end(); ++h) area += CGAL::to_double(h->area());
    }
  };
  if (!im.tiled()) {
    for (const auto& [key, t] : im.tiles) add(t);
    return area;
  }
  const TileKey lo{im.Index(box.min().x()), im.Index(box.min().y())};
  const TileKey hi{im.Index(box.max().x()), im.Index(box.max().y())};
  for (auto it = im.tiles.lower_bound({lo.first, lo.second});
       it != im.tiles.end() && it->first.first <= hi.first; ++it)
    if (it->first.second >= lo.second && it->first.second <= hi.second) add(it->second);
  return area;
}

std::vector<Segment2> ChainedChords(const std::vector<Segment2>& pieces, double max_turn_rad,
                                    double min_chord_m) {
  std::unordered_map<Vec2, std::vector<int>, ExactPointHash, ExactPointEqual> starting_at;
  for (std::size_t i = 0; i < pieces.size(); ++i) starting_at[pieces[i].a].push_back(static_cast<int>(i));
  const double min_cos = std::cos(std::max(max_turn_rad, 1e-3));  // 0: collinear, to rounding
  std::vector<Vec2> dir(pieces.size());
  for (std::size_t i = 0; i < pieces.size(); ++i) dir[i] = (pieces[i].b - pieces[i].a).normalized();
  // The piece that piece i runs on into (the straightest one starting at its end) and the
  // cosine of the turn there.
  std::vector<int> next(pieces.size(), -1);
  std::vector<double> next_cos(pieces.size(), -2.0);
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const auto it = starting_at.find(pieces[i].b);
    if (it == starting_at.end()) continue;
    next_cos[i] = min_cos - 1e-9;
    for (int j : it->second) {
      if (j == static_cast<int>(i)) continue;
      const double c = dir[i].dot(dir[static_cast<std::size_t>(j)]);
      if (c > next_cos[i]) {
        next_cos[i] = c;
        next[i] = j;
      }
    }
  }
  // Two pieces may pick the same successor (a vertex where two chains meet): the
  // straighter one keeps it, the other chain ends there.
  std::vector<double> prev_cos(pieces.size(), -2.0);
  for (std::size_t i = 0; i < pieces.size(); ++i)
    if (next[i] >= 0) prev_cos[next[i]] = std::max(prev_cos[next[i]], next_cos[i]);
  std::vector<char> has_prev(pieces.size(), 0);
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const int j = next[i];
    if (j < 0) continue;
    if (next_cos[i] < prev_cos[j] || has_prev[j]) next[i] = -1;  // one predecessor per piece
    else has_prev[j] = 1;
  }
  std::vector<char> used(pieces.size(), 0);
  std::vector<Segment2> out;
  // A chain also ends where its direction has turned by more than max_turn_rad in all
  // from its first piece's, so that it never curls: its chord keeps the boundary's
  // explored side on its left and stays near the pieces.
  auto chain_from = [&](int first) {
    int last = first;
    for (int i = first; i >= 0 && !used[i]; i = next[i]) {
      if (i != first && dir[first].dot(dir[i]) < min_cos) break;  // left for a chain of its own
      used[i] = 1;
      last = i;
    }
    const Segment2 chord{pieces[first].a, pieces[last].b};
    if (chord.length() >= min_chord_m) out.push_back(chord);
  };
  for (std::size_t i = 0; i < pieces.size(); ++i)
    if (!has_prev[i]) chain_from(static_cast<int>(i));
  for (std::size_t i = 0; i < pieces.size(); ++i)  // what is left lies on a closed loop
    if (!used[i]) chain_from(static_cast<int>(i));
  return out;
}

std::vector<JumpEdge> ExplorationPolygon::JumpEdges() const {
  // Jump pieces of the boundary, chained where one ends at the next's start and runs on
  // in the same direction: an edge cut by tile lines or by a collinear vertex is one edge.
  // Two scans' jump edges across one door, seen from two places, may meet in a shallow V
  // whose halves are both shorter than min_jump_edge_m: such short edges are joined where
  // the direction turns by up to jump_chain_turn_deg, so that the door stays a frontier.
  std::vector<Segment2> pieces;
  impl_->ForEachBoundaryEdge([&](const std::pair<Segment2, EdgeKind>& e) {
    if (e.second == EdgeKind::kJump) pieces.push_back(e.first);
  });
  // Straight edges first, as the paper has them; only the pieces too short to count on
  // their own are joined across a turn, so that an edge that counts stays as it was.
  std::vector<JumpEdge> out;
  for (const Segment2& e :
       LongPiecesAndChainedShortOnes(ChainedChords(pieces, 0.0, 0.0),
                                     impl_->options.jump_chain_turn_deg * M_PI / 180.0,
                                     impl_->options.min_jump_edge_m))
    out.push_back({e});
  return out;
}

std::vector<Segment2> LongPiecesAndChainedShortOnes(const std::vector<Segment2>& pieces,
                                                    double max_turn_rad, double min_chord_m) {
  std::vector<Segment2> out, short_ones;
  for (const Segment2& e : pieces) (e.length() >= min_chord_m ? out : short_ones).push_back(e);
  for (const Segment2& chord : ChainedChords(short_ones, max_turn_rad, min_chord_m)) out.push_back(chord);
  return out;
}

}  // namespace roomex

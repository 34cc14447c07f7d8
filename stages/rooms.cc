#include "stages/rooms.h"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <stdexcept>

#include "stages/polygon.h"
#include "stages/ring.h"

namespace roomex {
namespace {
using K = CGAL::Exact_predicates_exact_constructions_kernel;

CGAL::Polygon_2<K> ToCgal(const Ring2& r) {
  CGAL::Polygon_2<K> p;
  for (const Vec2& v : r) p.push_back(K::Point_2(v.x(), v.y()));
  if (p.orientation() == CGAL::CLOCKWISE) p.reverse_orientation();
  return p;
}

// The area two rings share, counted on a raster of at most ~40,000 cells over the
// overlap of their boxes (cells of at least 1 cm): about 1% of the area, which is all a
// threshold on the overlap needs, and tens of times faster than the exact intersection.
double OverlapAreaM2(const Ring2& a, const Eigen::AlignedBox2d& a_box, const Ring2& b,
                     const Eigen::AlignedBox2d& b_box) {
  const Eigen::AlignedBox2d box = a_box.intersection(b_box);
  if (box.isEmpty() || box.volume() <= 0.0) return 0.0;
  const double cell = std::max(0.01, std::sqrt(box.volume() / 40000.0));
  const int w = static_cast<int>(std::ceil(box.sizes().x() / cell)) + 1;
  const int h = static_cast<int>(std::ceil(box.sizes().y() / cell)) + 1;
  constexpr int kShift = 4;  // sub-cell vertices: 1/16 of a cell
  auto raster = [&](const Ring2& r) {
    cv::Mat1b m(h, w, static_cast<unsigned char>(0));
    std::vector<cv::Point> pts;
    pts.reserve(r.size());
    for (const Vec2& v : r) {
      const Vec2 q = (v - box.min()) / cell * double(1 << kShift);
      // Vertices far outside the box are clipped to a frame around it; the part of the
      // ring inside the box stays the same.
      pts.emplace_back(static_cast<int>(std::lround(std::clamp(q.x(), -1e6, 1e6))),
                       static_cast<int>(std::lround(std::clamp(q.y(), -1e6, 1e6))));
    }
    const cv::Point* p = pts.data();
    const int n = static_cast<int>(pts.size());
    cv::fillPoly(m, &p, &n, 1, cv::Scalar(255), cv::LINE_8, kShift);
    return m;
  };
  cv::Mat1b both;
  cv::bitwise_and(raster(a), raster(b), both);
  return cv::countNonZero(both) * cell * cell;
}

// The square bucket of side `cell_m` that p falls in (hash grids of line ends).
std::pair<long long, long long> BucketOf(const Vec2& p, double cell_m) {
  return {static_cast<long long>(std::floor(p.x() / cell_m)),
          static_cast<long long>(std::floor(p.y() / cell_m))};
}

// A line of A walked in a direction: entered at `in`, left at `out`.
struct Step {
  int line;
  bool reversed;  // entered at b, left at a
};
}  // namespace

void RoomsOptions::Validate() const {
  auto req = [](bool ok, const char* f, const char* w) {
    if (!ok) throw std::invalid_argument(std::string("rooms.") + f + ": " + w);
  };
  req(doorway_m > 0.0, "doorway_m", "must be > 0");
  req(min_area_m2 > 0.0, "min_area_m2", "must be > 0");
  req(wall_height_m > 0.0, "wall_height_m", "must be > 0");
  req(min_line_m >= 0.0, "min_line_m", "must be >= 0");
  req(max_turn_deg > 90.0 && max_turn_deg <= 180.0, "max_turn_deg", "must be in (90, 180]");
  req(max_outside_m >= 0.0, "max_outside_m", "must be >= 0");
  req(join_m >= 0.0 && join_m < doorway_m, "join_m", "must be in [0, doorway_m)");
  req(split_m >= 0.0, "split_m", "must be >= 0");
  req(min_explored_fraction >= 0.0 && min_explored_fraction <= 1.0, "min_explored_fraction",
      "must be in [0, 1]");
  req(max_known_overlap > 0.0 && max_known_overlap <= 1.0, "max_known_overlap",
      "must be in (0, 1]");
  req(window_m >= 0.0 && window_m <= 1e4, "window_m", "must be in [0, 10000] m (0 = all)");
  req(collinear_door_m == 0.0 || (collinear_door_m > doorway_m && collinear_door_m <= 10.0),
      "collinear_door_m", "must be 0 (off) or in (doorway_m, 10] m");
}

double IntersectionAreaM2(const Ring2& a, const Ring2& b) {
  if (!CheckRing(a, 1e-9).ok() || !CheckRing(b, 1e-9).ok()) return 0.0;
  std::vector<CGAL::Polygon_with_holes_2<K>> out;
  CGAL::intersection(ToCgal(a), ToCgal(b), std::back_inserter(out));
  double area = 0.0;
  for (const auto& pwh : out) {
    area += CGAL::to_double(pwh.outer_boundary().area());
    for (auto h = pwh.holes_begin(); h != pwh.holes_end(); ++h) area += CGAL::to_double(h->area());
  }
  return area;
}

void SetRoomPolygon(const Ring2& ring, double area_m2, Room* room) {
  room->polygon = ring;
  room->area_m2 = area_m2;
  room->bbox = Eigen::AlignedBox2d();
  for (const Vec2& v : ring) room->bbox.extend(v);
  room->cuboid.min().head<2>() = room->bbox.min();
  room->cuboid.max().head<2>() = room->bbox.max();
}

std::size_t CountRoomsOfTheirOwn(const std::vector<Room>& rooms) {
  return static_cast<std::size_t>(std::count_if(
      rooms.begin(), rooms.end(), [](const Room& r) { return r.merged_into < 0; }));
}

const char* ToString(Room::Source s) {
  switch (s) {
    case Room::Source::kWallLoop: return "wall_loop";
    case Room::Source::kGridClosed: return "grid_closed";
    case Room::Source::kGridFinal: return "grid_final";
  }
  return "wall_loop";
}

void RoomDetector::AddCollinearDoors(std::vector<Segment2>* pieces,
                                     std::vector<int>* piece_of) const {
  constexpr double kOffsetM = 0.1;
  const double cos_parallel = std::cos(10.0 * M_PI / 180.0);
  const double lo = options_.doorway_m, hi = options_.collinear_door_m;
  const int n = static_cast<int>(pieces->size());
  // Piece ends by buckets of the widest door: the facing end of a partner is among
  // those of the end's bucket and the eight around it.
  auto bucket_of = [hi](const Vec2& p) { return BucketOf(p, hi); };
  std::map<std::pair<long long, long long>, std::vector<int>> ends;  // 2 i + (end b)
  for (int i = 0; i < n; ++i) {
    ends[bucket_of((*pieces)[i].a)].push_back(2 * i);
    ends[bucket_of((*pieces)[i].b)].push_back(2 * i + 1);
  }
  auto end_point = [&](int e) { return e % 2 ? (*pieces)[e / 2].b : (*pieces)[e / 2].a; };
  // Does segment (p, q) cross a piece other than i and j (a wall inside the gap)?
  auto blocked = [&](const Vec2& p, const Vec2& q, int i, int j) {
    auto cross = [](const Vec2& u, const Vec2& v) { return u.x() * v.y() - u.y() * v.x(); };
    for (int k = 0; k < n; ++k) {
      if (k == i || k == j) continue;
      const Segment2& s = (*pieces)[k];
      const double d1 = cross(q - p, s.a - p), d2 = cross(q - p, s.b - p);
      const double d3 = cross(s.b - s.a, p - s.a), d4 = cross(s.b - s.a, q - s.a);
      if (((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0))) return true;
    }
    return false;
  };
  std::vector<Segment2> doors;
  for (int e = 0; e < 2 * n; ++e) {
    const int i = e / 2;
    const Segment2& si = (*pieces)[i];
    const Vec2 p = end_point(e);
    // The direction out of the wall at this end.
    const Vec2 out_i = (e % 2 ? si.b - si.a : si.a - si.b).normalized();
    const auto [bx, by] = bucket_of(p);
    for (long long dy = -1; dy <= 1; ++dy)
      for (long long dx = -1; dx <= 1; ++dx) {
        const auto it = ends.find({bx + dx, by + dy});
        if (it == ends.end()) continue;
        for (int f : it->second) {
          const int j = f / 2;
          // Each pair once, and never two pieces of one line.
          if (f <= e || j == i || (*piece_of)[j] == (*piece_of)[i]) continue;
          const Segment2& sj = (*pieces)[j];
          const Vec2 q = end_point(f);
          const Vec2 out_j = (f % 2 ? sj.b - sj.a : sj.a - sj.b).normalized();
          // Facing: each end points out towards the other, and the shorter wall lies on
          // the longer one's line (a short jamb's own direction is too noisy to judge).
          if (out_i.dot(-out_j) < cos_parallel) continue;
          const bool i_longer = si.length() >= sj.length();
          const Segment2& ref = i_longer ? si : sj;
          const Segment2& other = i_longer ? sj : si;
          const Vec2 dr = (ref.b - ref.a).normalized();
          auto off = [&](const Vec2& x) {
            const Vec2 r = x - ref.a;
            return std::abs(r.x() * dr.y() - r.y() * dr.x());
          };
          if (off(other.a) > kOffsetM || off(other.b) > kOffsetM) continue;
          const double gap = (q - p).dot(out_i);  // ahead of this end
          if (gap <= lo || gap > hi) continue;
          if (blocked(p, q, i, j)) continue;
          doors.push_back({p, q});
        }
      }
  }
  for (const Segment2& d : doors) {
    pieces->push_back(d);
    piece_of->push_back(-1);
  }
}

RoomDetector::RoomDetector(const RoomsOptions& options) : options_(options) {
  options_.Validate();
}

bool RoomDetector::Detect(const std::vector<Segment2>& A_in, const std::vector<Room>& known,
                          Room* room, const LoopFilter& accept) const {
  // Canonical order: the result must not depend on the order A arrives in.
  // Split lines at T-junctions (another line ends against their middle), so that a
  // wall running past several rooms can bound each of them.
  std::vector<Segment2> pieces;
  std::vector<int> piece_of;  // index into A_in
  for (int i = 0; i < static_cast<int>(A_in.size()); ++i) {
    const Segment2& s = A_in[i];
    if (!s.a.allFinite() || !s.b.allFinite() || s.length() < options_.min_line_m) continue;
    const double len = s.length();
    const Vec2 d = (s.b - s.a) / len;
    std::vector<double> cuts;
    for (int j = 0; j < static_cast<int>(A_in.size()); ++j) {
      if (j == i || A_in[j].length() < options_.min_line_m) continue;
      for (const Vec2& q : {A_in[j].a, A_in[j].b}) {
        const double t = (q - s.a).dot(d);
        const Vec2 r = q - s.a;
        const double off = std::abs(r.x() * d.y() - r.y() * d.x());
        if (t > options_.min_line_m && t < len - options_.min_line_m && off <= options_.split_m)
          cuts.push_back(t);
      }
    }
    std::sort(cuts.begin(), cuts.end());
    double from = 0.0;
    for (double t : cuts) {
      if (t - from < 0.5 * options_.min_line_m) continue;
      pieces.push_back({s.a + from * d, s.a + t * d});
      piece_of.push_back(i);
      from = t;
    }
    pieces.push_back({s.a + from * d, s.b});
    piece_of.push_back(i);
  }
  if (options_.collinear_door_m > 0.0) AddCollinearDoors(&pieces, &piece_of);
  // Pieces on the boundary of a known room are spent: a wall face bounds one room (the
  // room next door sees the other face of the wall).
  auto on_known = [&](const Segment2& s) {
    for (const Room& k : known)
      for (std::size_t v = 0; v < k.polygon.size(); ++v) {
        const Segment2 e{k.polygon[v], k.polygon[(v + 1) % k.polygon.size()]};
        auto dist = [&](const Vec2& p) { return PointSegmentDistance(p, e); };
        if (dist(s.a) < 0.02 && dist(s.b) < 0.02 && dist(s.mid()) < 0.02) return true;
      }
    return false;
  };
  // Pieces well inside a known room (its furniture, the far side of its walls) cannot
  // bound a new room that overlaps it by less than max_known_overlap: not walked.
  auto inside_known = [&](const Segment2& s) {
    for (const Room& k : known)
      if (k.bbox.contains(s.a) && k.bbox.contains(s.b) &&
          InsideRingBy(k.polygon, s.a, options_.join_m) &&
          InsideRingBy(k.polygon, s.b, options_.join_m) &&
          InsideRingBy(k.polygon, s.mid(), options_.join_m))
        return true;
    return false;
  };
  // Canonical order: the result must not depend on the order A arrives in.
  std::vector<int> order;
  for (int i = 0; i < static_cast<int>(pieces.size()); ++i)
    if (!on_known(pieces[i]) && !inside_known(pieces[i])) order.push_back(i);
  auto key = [&](int i) {
    const Segment2& s = pieces[i];
    const Vec2 lo = (s.a.x() < s.b.x() || (s.a.x() == s.b.x() && s.a.y() <= s.b.y())) ? s.a : s.b;
    const Vec2 hi = lo == s.a ? s.b : s.a;
    return std::make_tuple(lo.x(), lo.y(), hi.x(), hi.y());
  };
  std::sort(order.begin(), order.end(), [&](int x, int y) { return key(x) < key(y); });
  const int m = static_cast<int>(order.size());
  auto seg = [&](int j) -> const Segment2& { return pieces[order[j]]; };
  auto exit_point = [&](const Step& s) { return s.reversed ? seg(s.line).a : seg(s.line).b; };
  auto entry_point = [&](const Step& s) { return s.reversed ? seg(s.line).b : seg(s.line).a; };
  // Lines by the buckets (λ square) their ends fall in: the lines adjacent to a point
  // are among those of its bucket and the eight around it.
  const double cell = options_.doorway_m;
  auto bucket_of = [cell](const Vec2& p) { return BucketOf(p, cell); };
  std::map<std::pair<long long, long long>, std::vector<int>> buckets;
  for (int j = 0; j < m; ++j) {
    const auto ba = bucket_of(seg(j).a), bb = bucket_of(seg(j).b);
    buckets[ba].push_back(j);
    if (bb != ba) buckets[bb].push_back(j);
  }
  // The steps that may follow each step (a line walked one way: index 2 j + reversed),
  // best first. Which line is nearest or turns leftmost depends only on the two steps,
  // so it is worked out once here; the walk below takes the first successor its state
  // allows. Ends that touch (a corner, a T-junction) come first, the leftmost turn among
  // them (the smallest loop with the room on the left); then the nearest end within the
  // doorway length.
  struct Successor {
    Step step;
    std::pair<int, double> key;
  };
  std::vector<std::vector<Successor>> successors(2 * m);
  std::vector<int> near;
  for (int from = 0; from < 2 * m; ++from) {
    const Step cur{from / 2, (from % 2) == 1};
    const Vec2 p = exit_point(cur);
    const Vec2 dir = (exit_point(cur) - entry_point(cur)).normalized();
    near.clear();
    const auto [bx, by] = bucket_of(p);
    for (long long dy = -1; dy <= 1; ++dy)
      for (long long dx = -1; dx <= 1; ++dx)
        if (const auto it = buckets.find({bx + dx, by + dy}); it != buckets.end())
          near.insert(near.end(), it->second.begin(), it->second.end());
    std::sort(near.begin(), near.end());  // canonical order, each line once
    near.erase(std::unique(near.begin(), near.end()), near.end());
    std::vector<Successor>& out = successors[from];
    for (int j : near) {
      if (j == cur.line) continue;
      for (bool rev : {false, true}) {
        const Step next{j, rev};
        const Vec2 entry = entry_point(next);
        const double d = (entry - p).norm();
        if (d >= options_.doorway_m) continue;
        const Vec2 dj = (exit_point(next) - entry).normalized();
        // A walk along a room's walls never doubles back: that would step onto the other
        // face of the same wall (the room next door) at a door jamb. The room is kept on
        // the left of the walk (counter-clockwise loops): a line that starts behind the
        // current wall (on its right, farther than half a wall's thickness) belongs to
        // the room on the other side of that wall.
        if (dir.dot(dj) < std::cos(options_.max_turn_deg * M_PI / 180.0)) continue;
        const Vec2 q = entry - p;
        if (-(dir.x() * q.y() - dir.y() * q.x()) > options_.max_outside_m) continue;
        const double turn = std::atan2(dir.x() * dj.y() - dir.y() * dj.x(), dir.dot(dj));
        out.push_back({next, d <= options_.join_m ? std::make_pair(0, -turn)
                                                  : std::make_pair(1, d)});
      }
    }
    std::stable_sort(out.begin(), out.end(), [](const Successor& x, const Successor& y) {
      return x.key < y.key;
    });
  }

  std::set<std::vector<int>> rejected;  // loops (their lines) judged and turned down
  for (int start = 0; start < m; ++start) {
    for (bool start_reversed : {false, true}) {
      // N: lines found unfit to close a room from this start. The paper keeps one N for
      // all starts; a walk that begins against the room's orientation would then spend
      // lines of a room it has not yet tried the right way round.
      std::vector<char> in_n(m, 0);
      std::vector<Step> R{{start, start_reversed}};
      std::vector<char> in_r(m, 0);
      in_r[start] = 1;
      std::vector<std::vector<int>> tried;  // per depth: lines already tried from there
      tried.emplace_back();
      auto was_tried = [&](int j) {
        const std::vector<int>& t = tried.back();
        return std::find(t.begin(), t.end(), j) != t.end();
      };
      while (!R.empty()) {
        // findAdjacent(R.last, A, N): the best successor of R.last not in N, not tried
        // from here and not already on the walk (but the start, to close the loop at its
        // entry once the walk has three lines).
        int best = -1;
        bool best_rev = false;
        for (const Successor& c : successors[2 * R.back().line + (R.back().reversed ? 1 : 0)]) {
          const int j = c.step.line;
          if (in_n[j] || was_tried(j)) continue;
          if (j == start) {
            if (R.size() < 3 || c.step.reversed != R.front().reversed) continue;
          } else if (in_r[j]) {
            continue;
          }
          best = j;
          best_rev = c.step.reversed;
          break;
        }
        if (best < 0) {  // no adjacent line: R.last goes to N
          if (R.size() > 1) in_n[R.back().line] = 1;
          in_r[R.back().line] = 0;
          R.pop_back();
          tried.pop_back();
          continue;
        }
        tried.back().push_back(best);
        if (best == start) {
          Ring2 ring;
          for (const Step& s : R) {
            ring.push_back(entry_point(s));
            ring.push_back(exit_point(s));
          }
          // Merge ends that coincide (a corner without a gap).
          Ring2 clean;
          for (const Vec2& v : ring)
            if (clean.empty() || (v - clean.back()).norm() > 1e-6) clean.push_back(v);
          while (clean.size() > 1 && (clean.front() - clean.back()).norm() <= 1e-6) clean.pop_back();
          const RingCheck check = CheckRing(clean, 1e-6);
          // Only counter-clockwise loops enclose the space on the walk's left; a clockwise
          // loop means this start runs against its room: give it up.
          double area = check.ok() ? SignedArea(clean) : 0.0;
          if (check.ok() && area <= 0) break;
          // The same loop is met again from each of its lines: it is judged once.
          std::vector<int> loop_key;
          for (const Step& st : R) loop_key.push_back(st.line);
          std::sort(loop_key.begin(), loop_key.end());
          bool is_known = false, judged = false;
          if (area > options_.min_area_m2) judged = !rejected.insert(loop_key).second;
          if (area > options_.min_area_m2 && !judged) {
            Eigen::AlignedBox2d loop_box;
            for (const Vec2& v : clean) loop_box.extend(v);
            for (const Room& k : known) {
              const double enough = options_.max_known_overlap * std::min(area, k.area_m2);
              // The boxes' overlap bounds the rings': most pairs are settled without the
              // exact intersection.
              if (!k.bbox.isEmpty()) {
                const Eigen::AlignedBox2d both = loop_box.intersection(k.bbox);
                if (both.isEmpty() || both.volume() <= enough) continue;
              }
              if (OverlapAreaM2(clean, loop_box, k.polygon, k.bbox) > enough) {
                is_known = true;
                break;
              }
            }
          }
          if (area > options_.min_area_m2 && !judged && !is_known && (!accept || accept(clean))) {
            room->polygon = clean;
            room->area_m2 = area;
            room->bbox = Eigen::AlignedBox2d();
            for (const Vec2& v : clean) room->bbox.extend(v);
            room->cuboid = Eigen::AlignedBox3d(
                Eigen::Vector3d(room->bbox.min().x(), room->bbox.min().y(), 0.0),
                Eigen::Vector3d(room->bbox.max().x(), room->bbox.max().y(), options_.wall_height_m));
            room->lines.clear();
            for (const Step& s : R) {
              const int orig = piece_of[order[s.line]];
              if (orig < 0) continue;  // a collinear door, not a line of A
              if (room->lines.empty() || room->lines.back() != orig) room->lines.push_back(orig);
            }
            return true;
          }
          // Too small (a corner), self-crossing or known: the search goes on without R.last.
          if (R.size() > 1) {
            in_n[R.back().line] = 1;
            in_r[R.back().line] = 0;
            R.pop_back();
            tried.pop_back();
          } else {
            break;
          }
          continue;
        }
        R.push_back({best, best_rev});
        in_r[best] = 1;
        tried.emplace_back();
      }
    }
  }
  return false;
}

bool RoomDetector::DetectNear(const std::vector<Segment2>& A, const std::vector<Room>& known,
                              const Vec2& center_world, Room* room,
                              const LoopFilter& accept) const {
  if (options_.window_m <= 0.0) return Detect(A, known, room, accept);
  const Eigen::AlignedBox2d window(center_world - Vec2::Constant(options_.window_m),
                                   center_world + Vec2::Constant(options_.window_m));
  std::vector<Segment2> local;
  std::vector<int> index_in_A;
  Eigen::AlignedBox2d reach;  // of the local lines: any loop of them lies inside it
  for (int i = 0; i < static_cast<int>(A.size()); ++i) {
    Eigen::AlignedBox2d box(A[i].a);
    box.extend(A[i].b);
    if (!box.intersects(window)) continue;
    local.push_back(A[i]);
    index_in_A.push_back(i);
    reach.extend(box);
  }
  std::vector<Room> known_near;
  for (const Room& k : known)
    if (k.bbox.intersects(reach)) known_near.push_back(k);
  if (!Detect(local, known_near, room, accept)) return false;
  for (int& l : room->lines) l = index_in_A[l];
  return true;
}

void WallMap::Add(const Segment2& l) {
  if (!l.a.allFinite() || !l.b.allFinite() || l.length() < 1e-6) return;
  const Vec2 dl = (l.b - l.a) / l.length();
  for (Segment2& e : lines_) {
    const double len = e.length();
    const Vec2 de = (e.b - e.a) / len;
    if (std::abs(de.x() * dl.y() - de.y() * dl.x()) > std::sin(3.0 * M_PI / 180.0)) continue;
    auto off = [&](const Vec2& p) {
      const Vec2 q = p - e.a;
      return std::abs(q.x() * de.y() - q.y() * de.x());
    };
    if (off(l.a) > tolerance_m_ || off(l.b) > tolerance_m_) continue;
    const double ta = (l.a - e.a).dot(de), tb = (l.b - e.a).dot(de);
    const double lo = std::min(ta, tb), hi = std::max(ta, tb);
    if (lo > len + max_gap_m_ || hi < -max_gap_m_) continue;
    const double new_lo = std::min(0.0, lo), new_hi = std::max(len, hi);
    if (new_lo < -tolerance_m_ || new_hi > len + tolerance_m_) ++revision_;  // it grew
    const Vec2 origin = e.a;
    e.a = origin + new_lo * de;
    e.b = origin + new_hi * de;
    return;
  }
  lines_.push_back(l);
  ++revision_;
}

std::vector<Room> RoomDetector::DetectAll(const std::vector<Segment2>& A) const {
  std::vector<Room> rooms;
  Room r;
  while (Detect(A, rooms, &r)) {
    r.id = static_cast<int>(rooms.size());
    rooms.push_back(r);
    if (rooms.size() > A.size()) break;  // cannot happen: every room uses >= 3 lines
  }
  return rooms;
}

}  // namespace roomex

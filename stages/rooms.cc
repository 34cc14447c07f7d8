#include "stages/rooms.h"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "stages/polygon.h"

namespace roomex {
namespace {
using K = CGAL::Exact_predicates_exact_constructions_kernel;

CGAL::Polygon_2<K> ToCgal(const Ring2& r) {
  CGAL::Polygon_2<K> p;
  for (const Vec2& v : r) p.push_back(K::Point_2(v.x(), v.y()));
  if (p.orientation() == CGAL::CLOCKWISE) p.reverse_orientation();
  return p;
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
  req(max_known_overlap > 0.0 && max_known_overlap <= 1.0, "max_known_overlap",
      "must be in (0, 1]");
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

RoomDetector::RoomDetector(const RoomsOptions& options) : options_(options) {
  options_.Validate();
}

bool RoomDetector::Detect(const std::vector<Segment2>& A_in, const std::vector<Room>& known,
                          Room* room) const {
  // Canonical order: the result must not depend on the order A arrives in.
  // Lines of known rooms are spent: a wall face belongs to one room (the room next door
  // sees the other face of the wall).
  std::vector<char> spent(A_in.size(), 0);
  for (const Room& k : known)
    for (int i : k.lines)
      if (i >= 0 && i < static_cast<int>(A_in.size())) spent[i] = 1;
  std::vector<int> order;
  for (int i = 0; i < static_cast<int>(A_in.size()); ++i)
    if (!spent[i] && A_in[i].length() >= options_.min_line_m && A_in[i].a.allFinite() &&
        A_in[i].b.allFinite())
      order.push_back(i);
  auto key = [&](int i) {
    const Segment2& s = A_in[i];
    const Vec2 lo = (s.a.x() < s.b.x() || (s.a.x() == s.b.x() && s.a.y() <= s.b.y())) ? s.a : s.b;
    const Vec2 hi = lo == s.a ? s.b : s.a;
    return std::make_tuple(lo.x(), lo.y(), hi.x(), hi.y());
  };
  std::sort(order.begin(), order.end(), [&](int x, int y) { return key(x) < key(y); });
  const int m = static_cast<int>(order.size());
  auto seg = [&](int j) -> const Segment2& { return A_in[order[j]]; };
  auto exit_point = [&](const Step& s) { return s.reversed ? seg(s.line).a : seg(s.line).b; };
  auto entry_point = [&](const Step& s) { return s.reversed ? seg(s.line).b : seg(s.line).a; };

  std::vector<char> in_n(m, 0);  // N: lines found unfit to close a room
  for (int start = 0; start < m; ++start) {
    if (in_n[start]) continue;
    for (bool start_reversed : {false, true}) {
      std::vector<Step> R{{start, start_reversed}};
      std::vector<char> in_r(m, 0);
      in_r[start] = 1;
      std::vector<std::vector<char>> tried;  // per depth: lines already tried from there
      tried.emplace_back(m, 0);
      while (!R.empty()) {
        // findAdjacent(R.last, A, N): the nearest end within λ of R.last's exit.
        const Vec2 p = exit_point(R.back());
        const Vec2 dir = (exit_point(R.back()) - entry_point(R.back())).normalized();
        // A walk along a room's walls never doubles back: that would step onto the other
        // face of the same wall (the room next door) at a door jamb.
        auto turns_back = [&](int j, bool rev) {
          const Vec2 d = rev ? (seg(j).a - seg(j).b).normalized() : (seg(j).b - seg(j).a).normalized();
          return dir.dot(d) < std::cos(options_.max_turn_deg * M_PI / 180.0);
        };
        int best = -1;
        bool best_rev = false;
        double best_d = options_.doorway_m;
        for (int j = 0; j < m; ++j) {
          if (in_n[j] || tried.back()[j]) continue;
          if (in_r[j] && j != start) continue;
          if (j == R.back().line) continue;
          const double da = (seg(j).a - p).norm(), db = (seg(j).b - p).norm();
          if (j == start) {
            // Closing the loop: back into the starting line at its entry.
            const double d = (entry_point(R.front()) - p).norm();
            if (R.size() >= 3 && d < best_d && !turns_back(j, R.front().reversed)) {
              best = j;
              best_d = d;
            }
            continue;
          }
          if (da < best_d && !turns_back(j, false)) {
            best = j, best_rev = false, best_d = da;
          }
          if (db < best_d && !turns_back(j, true)) {
            best = j, best_rev = true, best_d = db;
          }
        }
        if (best < 0) {  // no adjacent line: R.last goes to N
          if (R.size() > 1) in_n[R.back().line] = 1;
          in_r[R.back().line] = 0;
          R.pop_back();
          tried.pop_back();
          continue;
        }
        tried.back()[best] = 1;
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
          double area = check.ok() ? std::abs(SignedArea(clean)) : 0.0;
          bool is_known = false;
          if (area > options_.min_area_m2) {
            for (const Room& k : known) {
              const double inter = IntersectionAreaM2(clean, k.polygon);
              if (inter > options_.max_known_overlap * std::min(area, k.area_m2)) is_known = true;
            }
          }
          if (area > options_.min_area_m2 && !is_known) {
            if (SignedArea(clean) < 0) std::reverse(clean.begin(), clean.end());
            room->polygon = clean;
            room->area_m2 = area;
            room->bbox = Eigen::AlignedBox2d();
            for (const Vec2& v : clean) room->bbox.extend(v);
            room->cuboid = Eigen::AlignedBox3d(
                Eigen::Vector3d(room->bbox.min().x(), room->bbox.min().y(), 0.0),
                Eigen::Vector3d(room->bbox.max().x(), room->bbox.max().y(), options_.wall_height_m));
            room->lines.clear();
            for (const Step& s : R) room->lines.push_back(order[s.line]);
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
        tried.emplace_back(m, 0);
      }
    }
  }
  return false;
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

// LoadYamlWorld: roomex's own world format, a floor plan of wall polylines, doors and
// furniture in YAML. Units are metres and degrees; the frame is the world frame (z up,
// floor at z = 0).
//
//   name: office                 # optional; default: the file's stem
//   wall_height_m: 2.6           # optional, > 0; default 2.6
//   wall_thickness_m: 0.12       # optional, > 0; default 0.12 (per-wall override below)
//   floor: true                  # optional; slab with its top at z = 0 (default true)
//   ceiling: true                # optional; slab with its bottom at z = wall_height_m
//                                #   (default true); both cover the walls' bounding box
//                                #   plus 0.5 m and are 0.1 m thick
//   start: [x, y, yaw_deg]       # required; the robot's start pose
//   walls:                       # required, at least one polyline
//     - points: [[x, y], ...]    # required, >= 2 points (>= 3 when closed)
//       closed: false            # optional; also join the last point to the first
//       thickness_m: 0.12        # optional; default wall_thickness_m
//       height_m: 2.6            # optional; default wall_height_m
//   doors:                       # optional
//     - center: [x, y]           # required; on (or near) a wall's centreline
//       width_m: 0.9             # optional, > 0; default 0.9
//       height_m: 2.0            # optional, > 0; below the wall's height a lintel
//                                #   is kept above the opening; absent = full height
//   furniture:                   # optional; each item has a `type`
//     - {type: box, center: [x, y], size: [sx, sy, sz], yaw_deg: 0, z_m: 0}
//     - {type: table, center: [x, y], size: [sx, sy], height_m: 0.75,
//        top_thickness_m: 0.04, leg_size_m: 0.05, yaw_deg: 0}
//     - {type: chair, center: [x, y], yaw_deg: 0, seat_size_m: 0.45,
//        seat_height_m: 0.45, back_height_m: 0.9}    # faces +x of its yaw; back at -x
//     - {type: wardrobe, center: [x, y], size: [w, d] or [w, d, h], yaw_deg: 0}
//                                                    # h defaults to 2.0
//   rooms:                       # optional; the true rooms (ground truth for scoring
//                                #   room detection); they add nothing to the mesh
//     - name: S1                 # required, non-empty, unique among the rooms
//       polygon: [[x, y], ...]   # either: >= 3 vertices, simple, non-zero area; stored
//                                #   counter-clockwise (a clockwise ring is reversed)
//     - {name: corridor, box: [x0, y0, x1, y1]}  # or: an axis-aligned box, x1 > x0,
//                                #   y1 > y0 (exactly one of polygon and box)
//   A room's polygon is its area between the wall centrelines (so neighbouring rooms
//   share edges and the rooms of a floor tile it); a corridor counts as a room.
//
// Geometry: every wall segment becomes a box along the segment, thickness wide, extended
// by thickness/2 at both ends so that corners and T-junctions overlap. A door cuts a
// gap of width_m (measured along the segment, centred at the door's projection) out of
// every segment whose centreline passes within thickness/2 + 1 cm of the door's centre;
// a door that cuts no wall is an error.
//
// Parsing is strict: an unknown key, a missing required key, a wrong type or a value out
// of range is a std::runtime_error "<file>: <key path>: <problem> (line N)", for example
// "office.yaml: furniture[3].sise: unknown key (line 40)".
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sim/world.h"
#include "stages/polygon.h"

namespace roomex::sim {
namespace {

constexpr double kSlabThickness_m = 0.1;     // floor and ceiling slabs
constexpr double kSlabMargin_m = 0.5;        // slabs extend this beyond the walls
constexpr double kDoorTolerance_m = 0.01;    // door centre to centreline, beyond t/2
constexpr double kChairPartThickness_m = 0.04;  // seat, backrest
constexpr double kChairLegSize_m = 0.04;
constexpr double kMinRoomArea_m2 = 1e-6;     // a smaller room polygon is degenerate

double DegToRad(double deg) { return deg * kPi / 180.0; }

// Strict accessors that know the file and the key path of every node.
class Parser {
 public:
  explicit Parser(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const std::string& path, const YAML::Node& node,
                         const std::string& problem) const {
    std::string msg = file_ + ": ";
    if (!path.empty()) msg += path + ": ";
    msg += problem;
    if (node.IsDefined() && node.Mark().line >= 0) {
      msg += " (line " + std::to_string(node.Mark().line + 1) + ")";
    }
    throw std::runtime_error(msg);
  }

  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  static std::string Index(const std::string& path, std::size_t i) {
    return path + "[" + std::to_string(i) + "]";
  }

  // `node` must be a map whose keys are all in `allowed`.
  void CheckMap(const YAML::Node& node, const std::string& path,
                const std::set<std::string>& allowed) const {
    if (!node.IsMap()) Fail(path, node, "expected a map");
    for (const auto& kv : node) {
      if (!kv.first.IsScalar()) Fail(path, kv.first, "keys must be strings");
      const std::string key = kv.first.Scalar();
      if (allowed.count(key) == 0) Fail(Join(path, key), kv.first, "unknown key");
    }
  }

  double Number(const YAML::Node& node, const std::string& path) const {
    double value = 0.0;
    if (!node.IsScalar() || !YAML::convert<double>::decode(node, value)) {
      Fail(path, node, "expected a number");
    }
    if (!std::isfinite(value)) Fail(path, node, "must be finite");
    return value;
  }

  // A number under `key` of `map`; `fallback` if absent (required if no fallback).
  double Number(const YAML::Node& map, const std::string& path, const std::string& key,
                std::optional<double> fallback) const {
    const YAML::Node node = map[key];
    if (!node.IsDefined() || node.IsNull()) {
      if (!fallback) Fail(Join(path, key), map, "missing required key");
      return *fallback;
    }
    return Number(node, Join(path, key));
  }

  double Positive(const YAML::Node& map, const std::string& path, const std::string& key,
                  std::optional<double> fallback) const {
    const double value = Number(map, path, key, fallback);
    if (!(value > 0.0)) Fail(Join(path, key), map[key], "must be > 0");
    return value;
  }

  double NonNegative(const YAML::Node& map, const std::string& path,
                     const std::string& key, std::optional<double> fallback) const {
    const double value = Number(map, path, key, fallback);
    if (value < 0.0) Fail(Join(path, key), map[key], "must be >= 0");
    return value;
  }

  bool Bool(const YAML::Node& map, const std::string& path, const std::string& key,
            bool fallback) const {
    const YAML::Node node = map[key];
    if (!node.IsDefined() || node.IsNull()) return fallback;
    bool value = false;
    if (!node.IsScalar() || !YAML::convert<bool>::decode(node, value)) {
      Fail(Join(path, key), node, "expected true or false");
    }
    return value;
  }

  std::string String(const YAML::Node& map, const std::string& path,
                     const std::string& key, std::optional<std::string> fallback) const {
    const YAML::Node node = map[key];
    if (!node.IsDefined() || node.IsNull()) {
      if (!fallback) Fail(Join(path, key), map, "missing required key");
      return *fallback;
    }
    if (!node.IsScalar()) Fail(Join(path, key), node, "expected a string");
    return node.Scalar();
  }

  // A list of numbers under `key` with a length in [min_len, max_len]; required.
  std::vector<double> Numbers(const YAML::Node& map, const std::string& path,
                              const std::string& key, std::size_t min_len,
                              std::size_t max_len) const {
    const std::string p = Join(path, key);
    const YAML::Node node = map[key];
    if (!node.IsDefined() || node.IsNull()) Fail(p, map, "missing required key");
    return Numbers(node, p, min_len, max_len);
  }

  std::vector<double> Numbers(const YAML::Node& node, const std::string& p,
                              std::size_t min_len, std::size_t max_len) const {
    const std::string want =
        min_len == max_len ? std::to_string(min_len)
                           : std::to_string(min_len) + " or " + std::to_string(max_len);
    if (!node.IsSequence() || node.size() < min_len || node.size() > max_len) {
      Fail(p, node, "expected a list of " + want + " numbers");
    }
    std::vector<double> out;
    for (std::size_t i = 0; i < node.size(); ++i) out.push_back(Number(node[i], Index(p, i)));
    return out;
  }

  // An optional list under `key`: an undefined or null node gives an empty list.
  YAML::Node List(const YAML::Node& map, const std::string& path,
                  const std::string& key, bool required) const {
    const YAML::Node node = map[key];
    if (!node.IsDefined() || node.IsNull()) {
      if (required) Fail(Join(path, key), map, "missing required key");
      return YAML::Node(YAML::NodeType::Sequence);
    }
    if (!node.IsSequence()) Fail(Join(path, key), node, "expected a list");
    return node;
  }

 private:
  std::string file_;
};

struct WallSegment {
  Eigen::Vector2d a, b;
  double thickness_m = 0.12;
  double height_m = 2.6;
  // Gaps [from, to] in metres along the segment from `a`, and the lintel bottom of each
  // (>= height_m: no lintel).
  std::vector<std::pair<double, double>> gaps;
  std::vector<double> gap_top_m;
};

Eigen::Vector2d Rotate(const Eigen::Vector2d& v, double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

// A box whose footprint runs along a segment from `from_m` to `to_m` (metres from a).
void AddAlong(const WallSegment& w, double from_m, double to_m, double z0_m, double z1_m,
              TriangleMesh* mesh) {
  if (to_m - from_m < 1e-6 || z1_m - z0_m < 1e-6) return;
  const Eigen::Vector2d d = (w.b - w.a).normalized();
  const Eigen::Vector2d c = w.a + d * (0.5 * (from_m + to_m));
  mesh->AddBox({c.x(), c.y(), 0.5 * (z0_m + z1_m)},
               {to_m - from_m, w.thickness_m, z1_m - z0_m}, std::atan2(d.y(), d.x()));
}

void AddWall(const WallSegment& w, TriangleMesh* mesh) {
  const double length_m = (w.b - w.a).norm();
  const double lo = -0.5 * w.thickness_m, hi = length_m + 0.5 * w.thickness_m;
  // Sort the gaps and cut them out of [lo, hi]; overlapping gaps merge naturally.
  std::vector<std::size_t> order(w.gaps.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t i, std::size_t j) { return w.gaps[i].first < w.gaps[j].first; });
  double cursor = lo;
  for (std::size_t i : order) {
    const double g0 = std::clamp(w.gaps[i].first, lo, hi);
    const double g1 = std::clamp(w.gaps[i].second, lo, hi);
    if (g0 > cursor) AddAlong(w, cursor, g0, 0.0, w.height_m, mesh);
    if (w.gap_top_m[i] < w.height_m) AddAlong(w, g0, g1, w.gap_top_m[i], w.height_m, mesh);
    cursor = std::max(cursor, g1);
  }
  AddAlong(w, cursor, hi, 0.0, w.height_m, mesh);
}

void AddTable(const Eigen::Vector2d& c, double sx, double sy, double height_m,
              double top_m, double leg_m, double yaw_rad, TriangleMesh* mesh) {
  mesh->AddBox({c.x(), c.y(), height_m - 0.5 * top_m}, {sx, sy, top_m}, yaw_rad);
  const double leg_height_m = height_m - top_m;
  for (int ix = -1; ix <= 1; ix += 2) {
    for (int iy = -1; iy <= 1; iy += 2) {
      const Eigen::Vector2d p =
          c + Rotate({ix * (0.5 * sx - 0.5 * leg_m), iy * (0.5 * sy - 0.5 * leg_m)}, yaw_rad);
      mesh->AddBox({p.x(), p.y(), 0.5 * leg_height_m}, {leg_m, leg_m, leg_height_m}, yaw_rad);
    }
  }
}

void AddChair(const Eigen::Vector2d& c, double seat_m, double seat_height_m,
              double back_height_m, double yaw_rad, TriangleMesh* mesh) {
  AddTable(c, seat_m, seat_m, seat_height_m, kChairPartThickness_m, kChairLegSize_m,
           yaw_rad, mesh);
  const Eigen::Vector2d p = c + Rotate({-0.5 * seat_m + 0.5 * kChairPartThickness_m, 0.0},
                                       yaw_rad);
  const double back_m = back_height_m - seat_height_m;
  mesh->AddBox({p.x(), p.y(), seat_height_m + 0.5 * back_m},
               {kChairPartThickness_m, seat_m, back_m}, yaw_rad);
}

Eigen::Vector2d Point2(const Parser& parser, const YAML::Node& map,
                       const std::string& path, const std::string& key) {
  const std::vector<double> v = parser.Numbers(map, path, key, 2, 2);
  return {v[0], v[1]};
}

void ParseFurniture(const Parser& parser, const YAML::Node& item, const std::string& p,
                    TriangleMesh* mesh) {
  if (!item.IsMap()) parser.Fail(p, item, "expected a map");
  const std::string type = parser.String(item, p, "type", std::nullopt);
  if (type == "box") {
    parser.CheckMap(item, p, {"type", "center", "size", "yaw_deg", "z_m"});
    const Eigen::Vector2d c = Point2(parser, item, p, "center");
    const std::vector<double> size = parser.Numbers(item, p, "size", 3, 3);
    for (std::size_t i = 0; i < 3; ++i) {
      if (!(size[i] > 0.0)) parser.Fail(Parser::Index(p + ".size", i), item["size"][i], "must be > 0");
    }
    const double yaw = DegToRad(parser.Number(item, p, "yaw_deg", 0.0));
    const double z_m = parser.NonNegative(item, p, "z_m", 0.0);
    mesh->AddBox({c.x(), c.y(), z_m + 0.5 * size[2]}, {size[0], size[1], size[2]}, yaw);
  } else if (type == "table") {
    parser.CheckMap(item, p, {"type", "center", "size", "height_m", "top_thickness_m",
                              "leg_size_m", "yaw_deg"});
    const Eigen::Vector2d c = Point2(parser, item, p, "center");
    const std::vector<double> size = parser.Numbers(item, p, "size", 2, 2);
    for (std::size_t i = 0; i < 2; ++i) {
      if (!(size[i] > 0.0)) parser.Fail(Parser::Index(p + ".size", i), item["size"][i], "must be > 0");
    }
    const double height_m = parser.Positive(item, p, "height_m", 0.75);
    const double top_m = parser.Positive(item, p, "top_thickness_m", 0.04);
    const double leg_m = parser.Positive(item, p, "leg_size_m", 0.05);
    const double yaw = DegToRad(parser.Number(item, p, "yaw_deg", 0.0));
    if (top_m >= height_m) {
      parser.Fail(p + ".top_thickness_m", item, "must be less than height_m");
    }
    if (2.0 * leg_m > std::min(size[0], size[1])) {
      parser.Fail(p + ".leg_size_m", item, "two legs do not fit across the table");
    }
    AddTable(c, size[0], size[1], height_m, top_m, leg_m, yaw, mesh);
  } else if (type == "chair") {
    parser.CheckMap(item, p, {"type", "center", "yaw_deg", "seat_size_m", "seat_height_m",
                              "back_height_m"});
    const Eigen::Vector2d c = Point2(parser, item, p, "center");
    const double yaw = DegToRad(parser.Number(item, p, "yaw_deg", 0.0));
    const double seat_m = parser.Positive(item, p, "seat_size_m", 0.45);
    const double seat_height_m = parser.Positive(item, p, "seat_height_m", 0.45);
    const double back_height_m = parser.Positive(item, p, "back_height_m", 0.9);
    if (seat_m < 2.0 * kChairLegSize_m + 0.01) {
      parser.Fail(p + ".seat_size_m", item, "must be at least 0.09");
    }
    if (seat_height_m <= kChairPartThickness_m) {
      parser.Fail(p + ".seat_height_m", item, "must be more than 0.04");
    }
    if (back_height_m <= seat_height_m) {
      parser.Fail(p + ".back_height_m", item, "must be more than seat_height_m");
    }
    AddChair(c, seat_m, seat_height_m, back_height_m, yaw, mesh);
  } else if (type == "wardrobe") {
    parser.CheckMap(item, p, {"type", "center", "size", "yaw_deg"});
    const Eigen::Vector2d c = Point2(parser, item, p, "center");
    std::vector<double> size = parser.Numbers(item, p, "size", 2, 3);
    for (std::size_t i = 0; i < size.size(); ++i) {
      if (!(size[i] > 0.0)) parser.Fail(Parser::Index(p + ".size", i), item["size"][i], "must be > 0");
    }
    if (size.size() == 2) size.push_back(2.0);
    const double yaw = DegToRad(parser.Number(item, p, "yaw_deg", 0.0));
    mesh->AddBox({c.x(), c.y(), 0.5 * size[2]}, {size[0], size[1], size[2]}, yaw);
  } else {
    parser.Fail(p + ".type", item["type"],
                "unknown furniture type '" + type + "' (expected box, table, chair or wardrobe)");
  }
}

// One entry of `rooms`: {name, polygon} or {name, box}.
TrueRoom ParseRoom(const Parser& parser, const YAML::Node& item, const std::string& p) {
  if (!item.IsMap()) parser.Fail(p, item, "expected a map");
  parser.CheckMap(item, p, {"name", "polygon", "box"});
  TrueRoom room;
  room.name = parser.String(item, p, "name", std::nullopt);
  if (room.name.empty()) parser.Fail(p + ".name", item["name"], "must not be empty");
  const YAML::Node poly = item["polygon"];
  const YAML::Node box = item["box"];
  const bool has_poly = poly.IsDefined() && !poly.IsNull();
  const bool has_box = box.IsDefined() && !box.IsNull();
  if (has_poly && has_box) parser.Fail(p, item, "give either polygon or box, not both");
  if (!has_poly && !has_box) parser.Fail(p, item, "needs a polygon or a box");
  if (has_box) {
    const std::vector<double> b = parser.Numbers(item, p, "box", 4, 4);
    if (!(b[2] > b[0])) parser.Fail(p + ".box", box, "needs x1 > x0 in [x0, y0, x1, y1]");
    if (!(b[3] > b[1])) parser.Fail(p + ".box", box, "needs y1 > y0 in [x0, y0, x1, y1]");
    room.polygon = {{b[0], b[1]}, {b[2], b[1]}, {b[2], b[3]}, {b[0], b[3]}};
    return room;
  }
  const std::string pp = p + ".polygon";
  if (!poly.IsSequence()) parser.Fail(pp, poly, "expected a list of [x, y] vertices");
  if (poly.size() < 3) parser.Fail(pp, poly, "needs at least 3 vertices");
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const std::vector<double> v = parser.Numbers(poly[k], Parser::Index(pp, k), 2, 2);
    room.polygon.emplace_back(v[0], v[1]);
  }
  const RingCheck check = CheckRing(room.polygon, kMinRoomArea_m2);
  if (!check.ok()) parser.Fail(pp, poly, check.message);
  if (SignedArea(room.polygon) < 0.0) std::reverse(room.polygon.begin(), room.polygon.end());
  return room;
}

World Parse(const Parser& parser, const YAML::Node& root, const std::string& path) {
  parser.CheckMap(root, "", {"name", "wall_height_m", "wall_thickness_m", "floor", "ceiling",
                             "start", "walls", "doors", "furniture", "rooms"});
  World world;
  world.name = parser.String(root, "", "name", std::filesystem::path(path).stem().string());
  world.wall_height_m = parser.Positive(root, "", "wall_height_m", 2.6);
  const double thickness_m = parser.Positive(root, "", "wall_thickness_m", 0.12);
  const bool floor = parser.Bool(root, "", "floor", true);
  const bool ceiling = parser.Bool(root, "", "ceiling", true);
  const std::vector<double> start = parser.Numbers(root, "", "start", 3, 3);
  world.start.x_m = start[0];
  world.start.y_m = start[1];
  world.start.yaw_rad = DegToRad(start[2]);

  // Walls.
  std::vector<WallSegment> segments;
  const YAML::Node walls = parser.List(root, "", "walls", true);
  if (walls.size() == 0) parser.Fail("walls", walls, "needs at least one wall");
  for (std::size_t i = 0; i < walls.size(); ++i) {
    const std::string p = Parser::Index("walls", i);
    const YAML::Node w = walls[i];
    parser.CheckMap(w, p, {"points", "thickness_m", "height_m", "closed"});
    const double t_m = parser.Positive(w, p, "thickness_m", thickness_m);
    const double h_m = parser.Positive(w, p, "height_m", world.wall_height_m);
    const bool closed = parser.Bool(w, p, "closed", false);
    const YAML::Node pts = w["points"];
    if (!pts.IsDefined() || pts.IsNull()) parser.Fail(p + ".points", w, "missing required key");
    if (!pts.IsSequence()) parser.Fail(p + ".points", pts, "expected a list of [x, y] points");
    const std::size_t need = closed ? 3 : 2;
    if (pts.size() < need) {
      parser.Fail(p + ".points", pts, "needs at least " + std::to_string(need) + " points");
    }
    std::vector<Eigen::Vector2d> points;
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const std::vector<double> v =
          parser.Numbers(pts[k], Parser::Index(p + ".points", k), 2, 2);
      points.emplace_back(v[0], v[1]);
    }
    const std::size_t n_segments = closed ? points.size() : points.size() - 1;
    for (std::size_t k = 0; k < n_segments; ++k) {
      WallSegment s;
      s.a = points[k];
      s.b = points[(k + 1) % points.size()];
      s.thickness_m = t_m;
      s.height_m = h_m;
      if ((s.b - s.a).norm() < 1e-6) {
        parser.Fail(Parser::Index(p + ".points", (k + 1) % points.size()), pts,
                    "repeats the previous point (zero-length wall)");
      }
      segments.push_back(s);
    }
  }

  // Doors cut gaps out of every segment they sit on.
  const YAML::Node doors = parser.List(root, "", "doors", false);
  for (std::size_t i = 0; i < doors.size(); ++i) {
    const std::string p = Parser::Index("doors", i);
    const YAML::Node d = doors[i];
    parser.CheckMap(d, p, {"center", "width_m", "height_m"});
    const Eigen::Vector2d c = Point2(parser, d, p, "center");
    const double width_m = parser.Positive(d, p, "width_m", 0.9);
    const double top_m = d["height_m"].IsDefined() && !d["height_m"].IsNull()
                             ? parser.Positive(d, p, "height_m", std::nullopt)
                             : std::numeric_limits<double>::infinity();
    bool cut = false;
    for (auto& s : segments) {
      const Eigen::Vector2d ab = s.b - s.a;
      const double length_m = ab.norm();
      const double along_m = std::clamp((c - s.a).dot(ab) / length_m, 0.0, length_m);
      const double dist_m = (s.a + ab / length_m * along_m - c).norm();
      if (dist_m > 0.5 * s.thickness_m + kDoorTolerance_m) continue;
      s.gaps.emplace_back(along_m - 0.5 * width_m, along_m + 0.5 * width_m);
      s.gap_top_m.push_back(top_m);
      cut = true;
    }
    if (!cut) parser.Fail(p + ".center", d["center"], "is not on any wall");
  }

  Eigen::AlignedBox2d extent;
  for (const auto& s : segments) {
    AddWall(s, &world.mesh);
    extent.extend(s.a);
    extent.extend(s.b);
  }

  const YAML::Node furniture = parser.List(root, "", "furniture", false);
  for (std::size_t i = 0; i < furniture.size(); ++i) {
    ParseFurniture(parser, furniture[i], Parser::Index("furniture", i), &world.mesh);
  }

  // Ground-truth rooms; names are unique.
  const YAML::Node rooms = parser.List(root, "", "rooms", false);
  std::map<std::string, std::size_t> room_index;
  for (std::size_t i = 0; i < rooms.size(); ++i) {
    const std::string p = Parser::Index("rooms", i);
    TrueRoom room = ParseRoom(parser, rooms[i], p);
    const auto [it, inserted] = room_index.emplace(room.name, i);
    if (!inserted) {
      parser.Fail(p + ".name", rooms[i]["name"],
                  "duplicate room name '" + room.name + "' (also " +
                      Parser::Index("rooms", it->second) + ")");
    }
    world.rooms.push_back(std::move(room));
  }

  const Eigen::Vector2d lo = extent.min().array() - kSlabMargin_m;
  const Eigen::Vector2d hi = extent.max().array() + kSlabMargin_m;
  const Eigen::Vector2d mid = 0.5 * (lo + hi), size = hi - lo;
  if (floor) {
    world.mesh.AddBox({mid.x(), mid.y(), -0.5 * kSlabThickness_m},
                      {size.x(), size.y(), kSlabThickness_m}, 0.0);
  }
  if (ceiling) {
    world.mesh.AddBox({mid.x(), mid.y(), world.wall_height_m + 0.5 * kSlabThickness_m},
                      {size.x(), size.y(), kSlabThickness_m}, 0.0);
  }
  return world;
}

}  // namespace

World LoadYamlWorld(const std::string& path) {
  Parser parser(path);
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw std::runtime_error(path + ": cannot open the world file");
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": YAML syntax error at line " +
                             std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) throw std::runtime_error(path + ": empty world file");
  try {
    return Parse(parser, root, path);
  } catch (const YAML::Exception& e) {  // should not happen; never let it escape untagged
    throw std::runtime_error(path + ": " + e.what());
  }
}

}  // namespace roomex::sim

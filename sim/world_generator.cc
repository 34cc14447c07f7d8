#include "sim/world_generator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

namespace roomex::sim {
namespace {

constexpr double kSpineWidthM = 2.2;   // the corridor joining the band corridors, x in [0, 2.2]
constexpr double kWallHalfM = 0.06;    // half the walls' thickness (0.12 m)
constexpr double kDoorM = 0.9;         // office doors, narrower than λ = 1 m
constexpr double kSpineDoorM = 0.95;   // from the spine into a band's corridor
constexpr double kOpeningM = 2.6;      // an open area's opening: wider than λ

// Uniform numbers from mt19937's own output (its sequence is fixed by the standard; the
// standard library's distributions are not).
class Random {
 public:
  explicit Random(std::uint32_t seed) : engine_(seed) {}
  double Uniform(double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(engine_()) / 4294967296.0);
  }
  bool Chance(double p) { return Uniform(0.0, 1.0) < p; }
  double Step(double lo, double hi, double step) {  // lo, lo + step, ..., hi
    const int n = static_cast<int>(std::floor((hi - lo) / step + 1e-9)) + 1;
    return lo + step * std::min(n - 1, static_cast<int>(Uniform(0.0, n)));
  }

 private:
  std::mt19937 engine_;
};

enum class Kind { kOffice, kHall, kOpenArea };

struct Row {
  double y_lo = 0, y_hi = 0;  // between the back wall and the corridor wall
  bool corridor_above = true; // a south row: its corridor is at y_hi
  std::vector<Kind> kinds;
  std::vector<double> x;      // kinds.size() + 1 boundaries, x[0] = the spine wall
};

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", std::abs(v) < 0.005 ? 0.0 : v);
  return b;
}
std::string Point(double x, double y) { return "[" + Num(x) + ", " + Num(y) + "]"; }

class Writer {
 public:
  void Wall(const std::vector<std::pair<double, double>>& pts, bool closed = false) {
    walls_ += "  - points: [";
    for (std::size_t i = 0; i < pts.size(); ++i)
      walls_ += (i ? ", " : "") + Point(pts[i].first, pts[i].second);
    walls_ += closed ? "]\n    closed: true\n" : "]\n";
  }
  void Door(double x, double y, double width_m) {
    doors_ += "  - {center: " + Point(x, y) + ", width_m: " + Num(width_m) + "}\n";
  }
  void Box(double x, double y, double sx, double sy, double sz) {
    furniture_ += "  - {type: box, center: " + Point(x, y) + ", size: [" + Num(sx) + ", " +
                  Num(sy) + ", " + Num(sz) + "]}\n";
  }
  void Table(double x, double y, double sx, double sy) {
    furniture_ += "  - {type: table, center: " + Point(x, y) + ", size: [" + Num(sx) + ", " +
                  Num(sy) + "]}\n";
  }
  void Chair(double x, double y, double yaw_deg) {
    furniture_ += "  - {type: chair, center: " + Point(x, y) + ", yaw_deg: " + Num(yaw_deg) + "}\n";
  }
  void Wardrobe(double x, double y, double sx, double sy) {
    furniture_ += "  - {type: wardrobe, center: " + Point(x, y) + ", size: [" + Num(sx) + ", " +
                  Num(sy) + ", 2.00]}\n";
  }
  void Room(const std::string& name, double x0, double y0, double x1, double y1) {
    rooms_ += "  - {name: " + name + ", box: [" + Num(x0) + ", " + Num(y0) + ", " + Num(x1) +
              ", " + Num(y1) + "]}\n";
  }
  std::string Yaml(const std::string& header) const {
    return header + "walls:\n" + walls_ + "\ndoors:\n" + doors_ + "\nfurniture:" +
           (furniture_.empty() ? std::string(" []\n") : "\n" + furniture_) + "\nrooms:\n" + rooms_;
  }

 private:
  std::string walls_, doors_, furniture_, rooms_;
};

// An office's furniture, in its back half (away from the corridor and its door): a desk
// against one side wall with its chair, a wardrobe on the back wall on the other side,
// sometimes a box in the back corner beside the desk.
void FurnishOffice(double x0, double x1, const Row& row, Random* rnd, Writer* w) {
  const double width = x1 - x0, depth = row.y_hi - row.y_lo;
  const double back = row.corridor_above ? row.y_lo : row.y_hi;
  const double in = row.corridor_above ? 1.0 : -1.0;  // from the back wall into the room
  const bool desk_left = rnd->Chance(0.5);
  if (width >= 2.6 && depth >= 3.5) {
    const double dx = 0.8, dy = rnd->Step(1.2, 1.6, 0.2);
    const double cx = desk_left ? x0 + kWallHalfM + 0.05 + dx / 2 : x1 - kWallHalfM - 0.05 - dx / 2;
    const double cy = back + in * (kWallHalfM + 0.7 + dy / 2);
    w->Table(cx, cy, dx, dy);
    // The chair faces the desk (a chair faces +x of its yaw).
    w->Chair(desk_left ? cx + dx / 2 + 0.3 : cx - dx / 2 - 0.3, cy, desk_left ? 180.0 : 0.0);
    if (rnd->Chance(0.4)) {
      const double s = rnd->Step(0.5, 0.6, 0.1);
      w->Box(cx, back + in * (kWallHalfM + 0.05 + s / 2), s, s, rnd->Step(0.5, 1.0, 0.1));
    }
  }
  if (width >= 2.4 && rnd->Chance(0.75)) {
    const double wx = std::min(rnd->Step(1.0, 1.6, 0.2), width - 1.6);
    if (wx >= 0.8) {
      const double cx = desk_left ? x1 - kWallHalfM - 0.05 - wx / 2 : x0 + kWallHalfM + 0.05 + wx / 2;
      w->Wardrobe(cx, back + in * (kWallHalfM + 0.02 + 0.3), wx, 0.6);
    }
  }
}

// A hall or an open area: two rows of tables across its middle, chairs facing them, a
// cabinet on the back wall.
void FurnishHall(double x0, double x1, const Row& row, Random* rnd, Writer* w) {
  const double depth = row.y_hi - row.y_lo;
  const double back = row.corridor_above ? row.y_lo : row.y_hi;
  const double in = row.corridor_above ? 1.0 : -1.0;
  const double cy = back + in * std::min(0.5 * depth, 2.2);
  const int tables = std::max(1, static_cast<int>((x1 - x0 - 1.5) / 2.6));
  const double pitch = (x1 - x0) / tables;
  for (int t = 0; t < tables; ++t) {
    const double cx = x0 + pitch * (t + 0.5);
    w->Table(cx, cy, 1.4, 0.8);
    if (rnd->Chance(0.7)) w->Chair(cx, cy - in * 0.7, in > 0 ? 90.0 : -90.0);
  }
  if (rnd->Chance(0.7)) w->Wardrobe(x0 + 0.5 * (x1 - x0), back + in * (kWallHalfM + 0.32), 1.2, 0.6);
}

}  // namespace

void GeneratorOptions::Validate() const {
  auto req = [](bool ok, const char* f, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("world generator: ") + f + ": " + what);
  };
  req(rooms >= 2 && rooms <= kMaxGeneratedRooms, "rooms", "must be in [2, 1024]");
  for (const double p : {hall_probability, open_area_probability, side_door_probability})
    req(p >= 0.0 && p <= 1.0, "probability", "must be in [0, 1]");
}

GeneratedFloor GenerateOfficeFloor(const GeneratorOptions& o) {
  o.Validate();
  Random rnd(o.seed);
  // Bands so that the floor comes out about square: a band is ~12 m deep and a room
  // ~4.5 m wide, so B bands of 2 rows hold N rooms in rows ~4.5 N / (2 B) long.
  const int bands = std::max(1, static_cast<int>(std::lround(std::sqrt(0.1875 * o.rooms))));
  const int rows_n = 2 * bands;
  std::vector<Row> rows(rows_n);
  std::vector<std::pair<double, double>> corridors;  // y ranges
  double y = 0.0;
  for (int b = 0; b < bands; ++b) {
    Row& south = rows[2 * b];
    Row& north = rows[2 * b + 1];
    const double d_south = rnd.Step(4.0, 6.0, 0.5), d_north = rnd.Step(4.0, 6.0, 0.5);
    const double c = rnd.Chance(0.3) ? 2.4 : 2.0;
    south = {y, y + d_south, true, {}, {}};
    corridors.emplace_back(y + d_south, y + d_south + c);
    north = {y + d_south + c, y + d_south + c + d_north, false, {}, {}};
    y = north.y_hi;
  }
  const double height = y;
  // Rooms per row as even as possible; natural widths, then every row scaled to the mean
  // row length so that the rows end at the same east wall.
  std::vector<std::vector<double>> widths(rows_n);
  double mean_length = 0.0;
  for (int r = 0; r < rows_n; ++r) {
    const int n = o.rooms / rows_n + (r < o.rooms % rows_n ? 1 : 0);
    for (int i = 0; i < n; ++i) {
      Kind k = Kind::kOffice;
      if (n > 1 && rnd.Chance(o.hall_probability)) k = Kind::kHall;
      else if (rnd.Chance(o.open_area_probability)) k = Kind::kOpenArea;
      rows[r].kinds.push_back(k);
      widths[r].push_back(k == Kind::kOffice ? rnd.Step(3.0, 5.5, 0.5) : rnd.Step(7.0, 10.0, 0.5));
    }
    double len = 0.0;
    for (double wdt : widths[r]) len += wdt;
    mean_length += len / rows_n;
  }
  const double row_length = std::max(4.0, std::round(mean_length * 2.0) / 2.0);
  const double width = kSpineWidthM + row_length;
  for (int r = 0; r < rows_n; ++r) {
    double len = 0.0;
    for (double wdt : widths[r]) len += wdt;
    Row& row = rows[r];
    row.x.push_back(kSpineWidthM);
    double acc = 0.0;
    for (std::size_t i = 0; i < widths[r].size(); ++i) {
      acc += widths[r][i] * row_length / std::max(len, 1e-9);
      row.x.push_back(i + 1 == widths[r].size() ? width
                                                 : kSpineWidthM + std::round(acc * 20.0) / 20.0);
    }
  }

  Writer w;
  w.Wall({{0, 0}, {width, 0}, {width, height}, {0, height}}, true);
  w.Wall({{kSpineWidthM, 0}, {kSpineWidthM, height}});
  w.Room("spine", 0, 0, kSpineWidthM, height);
  for (int b = 0; b < bands; ++b) {
    const auto [c0, c1] = corridors[b];
    w.Wall({{kSpineWidthM, c0}, {width, c0}});
    w.Wall({{kSpineWidthM, c1}, {width, c1}});
    if (b + 1 < bands) w.Wall({{kSpineWidthM, rows[2 * b + 1].y_hi}, {width, rows[2 * b + 1].y_hi}});
    w.Door(kSpineWidthM, 0.5 * (c0 + c1), kSpineDoorM);
    w.Room("corridor_" + std::to_string(b + 1), kSpineWidthM, c0, width, c1);
  }
  int room_count = 0;
  for (int r = 0; r < rows_n; ++r) {
    const Row& row = rows[r];
    const double wall_y = row.corridor_above ? row.y_hi : row.y_lo;  // the corridor wall
    for (std::size_t i = 0; i < row.kinds.size(); ++i) {
      const double x0 = row.x[i], x1 = row.x[i + 1], wdt = x1 - x0;
      if (i > 0) w.Wall({{x0, row.y_lo}, {x0, row.y_hi}});
      switch (row.kinds[i]) {
        case Kind::kOffice: {
          const double lo = x0 + 0.5 + kDoorM / 2, hi = x1 - 0.5 - kDoorM / 2;
          w.Door(lo < hi ? rnd.Uniform(lo, hi) : 0.5 * (x0 + x1), wall_y, kDoorM);
          break;
        }
        case Kind::kHall:
          w.Door(x0 + 0.25 * wdt, wall_y, kDoorM);
          w.Door(x0 + 0.75 * wdt, wall_y, kDoorM);
          break;
        case Kind::kOpenArea:
          w.Door(0.5 * (x0 + x1), wall_y, std::max(kDoorM, std::min(kOpeningM, wdt - 0.8)));
          break;
      }
      // A door to the previous room of the row, in the front half (furniture stands in
      // the back half).
      if (i > 0 && rnd.Chance(o.side_door_probability)) {
        const double mid = 0.5 * (row.y_lo + row.y_hi);
        const double front = row.corridor_above ? rnd.Uniform(mid, row.y_hi - 0.7)
                                                : rnd.Uniform(row.y_lo + 0.7, mid);
        w.Door(x0, front, kDoorM);
      }
      if (o.furniture) {
        if (row.kinds[i] == Kind::kOffice) FurnishOffice(x0, x1, row, &rnd, &w);
        else FurnishHall(x0, x1, row, &rnd, &w);
      }
      const char* prefix = row.kinds[i] == Kind::kOffice ? "office" :
                           row.kinds[i] == Kind::kHall   ? "hall" : "open";
      w.Room(std::string(prefix) + "_" + std::to_string(++room_count), x0, row.y_lo, x1, row.y_hi);
    }
  }

  const double first_corridor = 0.5 * (corridors[0].first + corridors[0].second);
  GeneratedFloor out;
  out.rooms = room_count;
  out.corridors = bands + 1;
  out.width_m = width;
  out.height_m = height;
  out.yaml = "# Generated by `roomex world generate --rooms " + std::to_string(o.rooms) +
             " --seed " + std::to_string(o.seed) + "` (sim/world_generator.h): " +
             std::to_string(room_count) + " rooms and " + std::to_string(bands + 1) +
             " corridors on " + Num(width) + " m x " + Num(height) + " m.\n"
             "name: office_floor_" + std::to_string(o.rooms) + "_seed" + std::to_string(o.seed) +
             "\nwall_height_m: 2.6\nwall_thickness_m: 0.12\nfloor: true\nceiling: true\n"
             "start: " + "[" + Num(0.5 * kSpineWidthM) + ", " + Num(first_corridor) + ", 0.0]\n\n";
  out.yaml = w.Yaml(out.yaml);
  return out;
}

}  // namespace roomex::sim

// Known-answer tests for the world loaders: boxes, the YAML world format (doors, strict
// parsing, the bundled worlds), PNG floor plans and STL / OBJ meshes.
#include "sim/world.h"

#include <gtest/gtest.h>

#include "tests/sim/test_files.h"
#include <sys/resource.h>

#include "tests/sim/png_encoder.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <deque>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace roomex::sim {
namespace {
using roomex::test::ErrorOf;
using roomex::test::WriteBytes;
using test::EncodePng;

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string WorldPath(const std::string& file) {
  return std::string(ROOMEX_SOURCE_DIR) + "/data/worlds/" + file;
}

std::string TempPath(const std::string& file) {
  std::string dir = ::testing::TempDir();
  if (!dir.empty() && dir.back() != '/') dir += '/';
  return dir + "roomex_world_test_" + file;
}




// Distance along a ray (unit `dir`) to the nearest triangle (Moller-Trumbore), or inf.
double CastM(const TriangleMesh& mesh, const Eigen::Vector3d& origin,
             const Eigen::Vector3d& dir, double max_m) {
  double best = kInf;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d v0 = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d e1 = mesh.vertices[t[1]].cast<double>() - v0;
    const Eigen::Vector3d e2 = mesh.vertices[t[2]].cast<double>() - v0;
    const Eigen::Vector3d p = dir.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-12) continue;
    const Eigen::Vector3d s = origin - v0;
    const double u = s.dot(p) / det;
    if (u < 0.0 || u > 1.0) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = dir.dot(q) / det;
    if (v < 0.0 || u + v > 1.0) continue;
    const double d = e2.dot(q) / det;
    if (d >= 0.0 && d <= max_m && d < best) best = d;
  }
  return best;
}

void ExpectBox(const Eigen::AlignedBox3d& box, const Eigen::Vector3d& min,
               const Eigen::Vector3d& max, double tol = 1e-5) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(box.min()[i], min[i], tol) << "min[" << i << "]";
    EXPECT_NEAR(box.max()[i], max[i], tol) << "max[" << i << "]";
  }
}

// ---- minimal writers for the test's own files -----------------------------------------

std::string EncodeBinaryStl(const TriangleMesh& mesh, const std::string& header) {
  std::string out(80, '\0');
  std::memcpy(out.data(), header.data(), std::min<std::size_t>(80, header.size()));
  const auto n = static_cast<std::uint32_t>(mesh.triangles.size());
  out.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : mesh.triangles) {
    const float normal[3] = {0, 0, 0};
    out.append(reinterpret_cast<const char*>(normal), 12);
    for (int k = 0; k < 3; ++k) out.append(reinterpret_cast<const char*>(mesh.vertices[t[k]].data()), 12);
    out.append(2, '\0');
  }
  return out;
}

std::string EncodeAsciiStl(const TriangleMesh& mesh) {
  std::ostringstream s;
  s << "solid test\n";
  for (const auto& t : mesh.triangles) {
    s << "  facet normal 0 0 0\n    outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const auto& v = mesh.vertices[t[k]];
      s << "      vertex " << v.x() << " " << v.y() << " " << v.z() << "\n";
    }
    s << "    endloop\n  endfacet\n";
  }
  s << "endsolid test\n";
  return s.str();
}

// ---- TriangleMesh ----------------------------------------------------------------------

TEST(WorldTest, AddBoxGivesTwelveOutwardTrianglesAndItsBounds) {
  TriangleMesh mesh;
  const Eigen::Vector3d center(1.0, 2.0, 3.0), size(2.0, 4.0, 6.0);
  mesh.AddBox(center, size, 0.0);
  ASSERT_EQ(mesh.triangles.size(), 12u);
  EXPECT_EQ(mesh.vertices.size(), 8u);
  ExpectBox(mesh.Bounds(), {0.0, 0.0, 0.0}, {2.0, 4.0, 6.0});
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>();
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    EXPECT_GT(normal.norm(), 0.0);
    EXPECT_GT(normal.dot((a + b + c) / 3.0 - center), 0.0) << "inward-facing triangle";
  }
}

TEST(WorldTest, AddBoxRotatesAboutTheVerticalAxis) {
  TriangleMesh quarter;
  quarter.AddBox({0.0, 0.0, 1.0}, {4.0, 2.0, 2.0}, kPi / 2.0);
  ExpectBox(quarter.Bounds(), {-1.0, -2.0, 0.0}, {1.0, 2.0, 2.0});
  TriangleMesh eighth;
  eighth.AddBox({5.0, 0.0, 0.5}, {2.0, 2.0, 1.0}, kPi / 4.0);
  const double r = std::sqrt(2.0);
  ExpectBox(eighth.Bounds(), {5.0 - r, -r, 0.0}, {5.0 + r, r, 1.0});
}

TEST(WorldTest, AppendOffsetsIndicesAndEmptyMeshHasEmptyBounds) {
  EXPECT_TRUE(TriangleMesh{}.Bounds().isEmpty());
  TriangleMesh a, b;
  a.AddBox({0, 0, 0}, {1, 1, 1}, 0.0);
  b.AddBox({10, 0, 0}, {1, 1, 1}, 0.0);
  a.Append(b);
  ASSERT_EQ(a.triangles.size(), 24u);
  for (std::size_t i = 12; i < 24; ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_GE(a.triangles[i][k], 8u);
  }
  ExpectBox(a.Bounds(), {-0.5, -0.5, -0.5}, {10.5, 0.5, 0.5});
}

// ---- YAML worlds -----------------------------------------------------------------------

TEST(WorldTest, LoadsTheBoxRoom) {
  const World world = World::LoadAny(WorldPath("box_room.yaml"));
  EXPECT_EQ(world.name, "box_room");
  EXPECT_DOUBLE_EQ(world.start.x_m, 3.0);
  EXPECT_DOUBLE_EQ(world.start.y_m, 2.0);
  EXPECT_DOUBLE_EQ(world.start.yaw_rad, 0.0);
  EXPECT_DOUBLE_EQ(world.wall_height_m, 2.6);
  EXPECT_EQ(world.mesh.triangles.size(), 6u * 12u);  // 4 walls, floor, ceiling
  ExpectBox(world.mesh.Bounds(), {-0.5, -0.5, -0.1}, {6.5, 4.5, 2.7});
  // From the centre, the inner faces of the walls (0.06 m half thickness).
  const Eigen::Vector3d o(3.0, 2.0, 1.3);
  EXPECT_NEAR(CastM(world.mesh, o, Eigen::Vector3d::UnitX(), 20.0), 2.94, 1e-5);
  EXPECT_NEAR(CastM(world.mesh, o, -Eigen::Vector3d::UnitY(), 20.0), 1.94, 1e-5);
  EXPECT_NEAR(CastM(world.mesh, o, Eigen::Vector3d::UnitZ(), 20.0), 1.3, 1e-5);
  EXPECT_NEAR(CastM(world.mesh, o, -Eigen::Vector3d::UnitZ(), 20.0), 1.3, 1e-5);
}

TEST(WorldTest, DoorCutsAGapThroughTheWall) {
  const World world = World::LoadAny(WorldPath("two_rooms.yaml"));
  EXPECT_EQ(world.name, "two_rooms");
  ExpectBox(world.mesh.Bounds(), {-0.5, -0.5, -0.1}, {9.5, 4.5, 2.7});
  // The door is at (5, 2), 1.0 m wide, in the wall x = 5 (0.12 m thick).
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  for (double z : {0.3, 1.3, 2.5}) {
    EXPECT_EQ(CastM(world.mesh, {4.8, 2.0, z}, x, 0.4), kInf) << "z " << z;
    EXPECT_EQ(CastM(world.mesh, {4.8, 2.45, z}, x, 0.4), kInf) << "z " << z;
    EXPECT_NEAR(CastM(world.mesh, {4.8, 2.55, z}, x, 0.4), 0.14, 1e-5) << "z " << z;
    EXPECT_NEAR(CastM(world.mesh, {4.8, 1.2, z}, x, 0.4), 0.14, 1e-5) << "z " << z;
  }
  // The wardrobe in room B is 2.0 m high, the table in room A 0.75 m.
  EXPECT_NEAR(CastM(world.mesh, {8.6, 3.0, 2.5}, -Eigen::Vector3d::UnitZ(), 5.0), 0.5, 1e-5);
  EXPECT_NEAR(CastM(world.mesh, {1.5, 3.0, 2.5}, -Eigen::Vector3d::UnitZ(), 5.0), 1.75, 1e-5);
}

TEST(WorldTest, DoorWithAHeightKeepsALintel) {
  const std::string path = TempPath("lintel.yaml");
  WriteBytes(path,
            "start: [1, 1, 0]\nfloor: false\nceiling: false\n"
            "walls: [{points: [[0, 0], [4, 0]]}]\n"
            "doors: [{center: [2, 0], width_m: 1.0, height_m: 2.0}]\n");
  const World world = LoadYamlWorld(path);
  EXPECT_EQ(world.name, "roomex_world_test_lintel");
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  EXPECT_EQ(CastM(world.mesh, {2.0, -0.5, 1.0}, y, 1.0), kInf);
  EXPECT_NEAR(CastM(world.mesh, {2.0, -0.5, 2.3}, y, 1.0), 0.44, 1e-5);
  EXPECT_NEAR(CastM(world.mesh, {1.0, -0.5, 1.0}, y, 1.0), 0.44, 1e-5);
  // Segments extend by half the thickness at both ends.
  ExpectBox(world.mesh.Bounds(), {-0.06, -0.06, 0.0}, {4.06, 0.06, 2.6});
}

TEST(WorldTest, FurnitureTypesHaveTheirShapes) {
  const std::string path = TempPath("furniture.yaml");
  WriteBytes(path,
            "start: [1, 1, 0]\nfloor: false\nceiling: false\n"
            "walls: [{points: [[0, 0], [10, 0]]}]\n"
            "furniture:\n"
            "  - {type: box, center: [1, 5], size: [1, 2, 0.5], z_m: 1.0}\n"
            "  - {type: table, center: [4, 5], size: [2, 1]}\n"
            "  - {type: chair, center: [7, 5]}\n"
            "  - {type: wardrobe, center: [9, 5], size: [1, 0.6]}\n");
  const World world = LoadYamlWorld(path);
  // wall 1 + box 1 + table 5 + chair 6 + wardrobe 1 boxes.
  EXPECT_EQ(world.mesh.triangles.size(), 14u * 12u);
  const Eigen::Vector3d down = -Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(CastM(world.mesh, {1, 5, 3}, down, 5), 1.5, 1e-5);    // box top at 1.5
  EXPECT_EQ(CastM(world.mesh, {1, 5, 0.5}, down, 5), kInf);  // floating box
  EXPECT_NEAR(CastM(world.mesh, {4, 5, 3}, down, 5), 2.25, 1e-5);   // table top 0.75
  EXPECT_EQ(CastM(world.mesh, {4, 5, 0.5}, down, 5), kInf);  // under the table
  EXPECT_NEAR(CastM(world.mesh, {2.5, 4.525, 0.3}, Eigen::Vector3d::UnitX(), 5), 0.5, 1e-5);  // leg
  EXPECT_NEAR(CastM(world.mesh, {7.1, 5, 3}, down, 5), 2.55, 1e-5);  // seat top 0.45
  EXPECT_NEAR(CastM(world.mesh, {6.8, 5, 3}, down, 5), 2.1, 1e-5);   // backrest 0.9
  EXPECT_NEAR(CastM(world.mesh, {9, 5, 3}, down, 5), 1.0, 1e-5);     // wardrobe 2.0
}

TEST(WorldTest, LoadsTheOfficeAndEveryFreePlaceIsReachable) {
  const World world = World::LoadAny(WorldPath("office.yaml"));
  EXPECT_EQ(world.name, "office");
  EXPECT_DOUBLE_EQ(world.wall_height_m, 2.6);
  EXPECT_GT(world.start.y_m, 8.3);  // in the corridor
  EXPECT_LT(world.start.y_m, 9.7);
  ExpectBox(world.mesh.Bounds(), {-0.5, -0.5, -0.1}, {30.5, 18.5, 2.7});
  ASSERT_EQ(world.mesh.triangles.size() % 12, 0u);
  ASSERT_EQ(world.mesh.vertices.size(), world.mesh.triangles.size() / 12 * 8);

  // Rasterise every box that reaches into 0.02-2.0 m onto a 5 cm grid, inflate by the
  // robot radius 0.3 m and flood-fill from the start: all free cells inside the outer
  // wall must be reachable.
  const double res = 0.05;
  const int nx = 600, ny = 360;  // [0, 30] x [0, 18]
  std::vector<std::uint8_t> occ(static_cast<std::size_t>(nx * ny), 0);
  for (std::size_t b = 0; b < world.mesh.vertices.size() / 8; ++b) {
    const auto* v = &world.mesh.vertices[8 * b];
    double z0 = kInf, z1 = -kInf;
    for (int k = 0; k < 8; ++k) {
      z0 = std::min<double>(z0, v[k].z());
      z1 = std::max<double>(z1, v[k].z());
    }
    if (z1 <= 0.02 || z0 >= 2.0) continue;
    const Eigen::Vector2d q[4] = {v[0].head<2>().cast<double>(), v[1].head<2>().cast<double>(),
                                  v[3].head<2>().cast<double>(), v[2].head<2>().cast<double>()};
    Eigen::AlignedBox2d footprint;
    for (const auto& corner : q) footprint.extend(corner);
    const int i0 = std::max(0, static_cast<int>(footprint.min().x() / res) - 1);
    const int i1 = std::min(nx - 1, static_cast<int>(footprint.max().x() / res) + 1);
    const int j0 = std::max(0, static_cast<int>(footprint.min().y() / res) - 1);
    const int j1 = std::min(ny - 1, static_cast<int>(footprint.max().y() / res) + 1);
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2d p((i + 0.5) * res, (j + 0.5) * res);
        bool inside = true;
        for (int k = 0; k < 4 && inside; ++k) {
          const Eigen::Vector2d e = q[(k + 1) % 4] - q[k], w = p - q[k];
          inside = e.x() * w.y() - e.y() * w.x() >= 0.0;
        }
        if (inside) occ[j * nx + i] = 1;
      }
    }
  }
  const int r = 6;  // 0.3 m
  std::vector<std::uint8_t> blocked(occ.size(), 0);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      if (!occ[j * nx + i]) continue;
      for (int dj = -r; dj <= r; ++dj) {
        for (int di = -r; di <= r; ++di) {
          const int a = i + di, c = j + dj;
          if (di * di + dj * dj <= r * r && a >= 0 && a < nx && c >= 0 && c < ny) {
            blocked[c * nx + a] = 1;
          }
        }
      }
    }
  }
  const int si = static_cast<int>(world.start.x_m / res), sj = static_cast<int>(world.start.y_m / res);
  ASSERT_FALSE(blocked[sj * nx + si]) << "the start is blocked";
  std::vector<std::uint8_t> seen(occ.size(), 0);
  std::deque<int> queue{sj * nx + si};
  seen[sj * nx + si] = 1;
  while (!queue.empty()) {
    const int cell = queue.front();
    queue.pop_front();
    const int i = cell % nx, j = cell / nx;
    const int next[4][2] = {{i + 1, j}, {i - 1, j}, {i, j + 1}, {i, j - 1}};
    for (const auto& n : next) {
      if (n[0] < 0 || n[0] >= nx || n[1] < 0 || n[1] >= ny) continue;
      const int id = n[1] * nx + n[0];
      if (!blocked[id] && !seen[id]) {
        seen[id] = 1;
        queue.push_back(id);
      }
    }
  }
  int free_cells = 0, unreachable = 0;
  for (std::size_t id = 0; id < occ.size(); ++id) {
    if (blocked[id]) continue;
    ++free_cells;
    if (!seen[id]) {
      ++unreachable;
      if (unreachable <= 5) {
        ADD_FAILURE() << "unreachable free cell at (" << (id % nx + 0.5) * res << ", "
                      << (id / nx + 0.5) * res << ")";
      }
    }
  }
  EXPECT_EQ(unreachable, 0) << "of " << free_cells << " free cells";
  EXPECT_GT(free_cells, 400 * 100);  // most of the 540 m2 is drivable
}

// ---- ground-truth rooms ----------------------------------------------------------------

double RingAreaM2(const Ring2& ring) {  // signed: > 0 counter-clockwise
  double a = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vec2& p = ring[i];
    const Vec2& q = ring[(i + 1) % ring.size()];
    a += p.x() * q.y() - p.y() * q.x();
  }
  return 0.5 * a;
}

double DistToRingM(const Ring2& ring, const Vec2& p) {
  double best = kInf;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vec2& a = ring[i];
    const Vec2 ab = ring[(i + 1) % ring.size()] - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

// Crossing-number test; meant for points not on the boundary.
bool InRing(const Ring2& ring, const Vec2& p) {
  bool in = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Vec2 &a = ring[i], &b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

const TrueRoom* FindRoom(const World& world, const std::string& name) {
  for (const auto& r : world.rooms) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

TEST(WorldTest, OfficeRoomsTileTheBuildingWithoutOverlap) {
  const World world = World::LoadAny(WorldPath("office.yaml"));
  ASSERT_EQ(world.rooms.size(), 13u);
  for (const char* name : {"S1", "S2", "S3", "S4", "S5", "N1", "N2", "N3", "N4", "N5", "N6",
                           "N7", "corridor"}) {
    EXPECT_NE(FindRoom(world, name), nullptr) << name;
  }
  double total_m2 = 0.0;
  for (const auto& r : world.rooms) {
    const double a = RingAreaM2(r.polygon);
    EXPECT_GT(a, 0.0) << r.name << " is not counter-clockwise";
    total_m2 += a;
  }
  EXPECT_NEAR(total_m2, 30.0 * 18.0, 0.1);
  ASSERT_NE(FindRoom(world, "S3"), nullptr);
  EXPECT_EQ(FindRoom(world, "S3")->polygon.size(), 6u);  // the L
  EXPECT_NEAR(RingAreaM2(FindRoom(world, "S3")->polygon), 47.0, 1e-9);

  // Pairwise overlap and coverage on a 0.1 m grid over the building plus a 0.5 m margin:
  // a sample is in at most one room, in exactly one inside the outer wall and in none
  // outside it. Samples on a room boundary (a wall centreline) are skipped.
  std::vector<int> samples(world.rooms.size(), 0);
  int overlaps = 0, uncovered = 0, outside = 0, on_walls = 0;
  for (int j = 0; j < 190; ++j) {
    for (int i = 0; i < 310; ++i) {
      const Vec2 p(-0.5 + 0.1 * i, -0.5 + 0.1 * j);
      bool on_wall = false;
      std::vector<std::size_t> in;
      for (std::size_t k = 0; k < world.rooms.size(); ++k) {
        if (DistToRingM(world.rooms[k].polygon, p) < 1e-6) on_wall = true;
        if (InRing(world.rooms[k].polygon, p)) in.push_back(k);
      }
      if (on_wall) {
        ++on_walls;
        continue;
      }
      const bool inside = p.x() > 0.0 && p.x() < 30.0 && p.y() > 0.0 && p.y() < 18.0;
      if (in.size() == 1) ++samples[in[0]];
      if (in.size() > 1 && ++overlaps <= 5) {
        ADD_FAILURE() << world.rooms[in[0]].name << " and " << world.rooms[in[1]].name
                      << " overlap at (" << p.x() << ", " << p.y() << ")";
      }
      if (inside && in.empty() && ++uncovered <= 5) {
        ADD_FAILURE() << "(" << p.x() << ", " << p.y() << ") is in no room";
      }
      if (!inside && !in.empty() && ++outside <= 5) {
        ADD_FAILURE() << world.rooms[in[0]].name << " reaches outside the building at ("
                      << p.x() << ", " << p.y() << ")";
      }
    }
  }
  EXPECT_EQ(overlaps, 0);
  EXPECT_EQ(uncovered, 0);
  EXPECT_EQ(outside, 0);
  EXPECT_GT(on_walls, 0);  // the grid does hit the centrelines
  // The samples agree with the shoelace areas (each interior sample stands for 0.01 m2,
  // each room loses about half a sample per 0.1 m of perimeter to its boundary).
  for (std::size_t k = 0; k < world.rooms.size(); ++k) {
    double perimeter_m = 0.0;
    const Ring2& ring = world.rooms[k].polygon;
    for (std::size_t v = 0; v < ring.size(); ++v) perimeter_m += (ring[(v + 1) % ring.size()] - ring[v]).norm();
    EXPECT_NEAR(samples[k] * 0.01, RingAreaM2(ring), 0.1 * perimeter_m)
        << world.rooms[k].name;
  }

  // The start is in the corridor.
  const TrueRoom* corridor = FindRoom(world, "corridor");
  ASSERT_NE(corridor, nullptr);
  EXPECT_TRUE(InRing(corridor->polygon, world.start.xy()));
  for (const auto& r : world.rooms) {
    if (r.name != "corridor") {
      EXPECT_FALSE(InRing(r.polygon, world.start.xy())) << r.name;
    }
  }
}

TEST(WorldTest, OfficeRoomEdgesRunAlongTheWalls) {
  // Every room edge is a wall centreline, except where a door cuts it: sample each edge
  // every 0.2 m (ends excluded) and cast both ways across it at 1 m height; a sample
  // inside a 0.12 m wall hits a face within 0.06 m on both sides.
  const World world = World::LoadAny(WorldPath("office.yaml"));
  ASSERT_EQ(world.rooms.size(), 13u);
  for (const auto& r : world.rooms) {
    const Ring2& ring = r.polygon;
    for (std::size_t v = 0; v < ring.size(); ++v) {
      const Vec2 a = ring[v], b = ring[(v + 1) % ring.size()];
      const double length_m = (b - a).norm();
      const Vec2 d = (b - a) / length_m;
      const Eigen::Vector3d across(-d.y(), d.x(), 0.0);
      int n = 0, in_wall = 0;
      for (double s = 0.1; s < length_m - 0.05; s += 0.2) {
        const Vec2 p = a + s * d;
        const Eigen::Vector3d o(p.x(), p.y(), 1.0);
        ++n;
        if (CastM(world.mesh, o, across, 1.0) <= 0.0601 &&
            CastM(world.mesh, o, -across, 1.0) <= 0.0601) {
          ++in_wall;
        }
      }
      ASSERT_GT(n, 0);
      EXPECT_GE(in_wall, 0.6 * n) << r.name << " edge " << v << " (" << a.transpose()
                                  << ") - (" << b.transpose() << "): " << in_wall << " of "
                                  << n << " samples in a wall";
    }
  }
}

TEST(WorldTest, SmallWorldsListTheirRooms) {
  const World box = World::LoadAny(WorldPath("box_room.yaml"));
  ASSERT_EQ(box.rooms.size(), 1u);
  EXPECT_NEAR(RingAreaM2(box.rooms[0].polygon), 24.0, 1e-9);
  EXPECT_TRUE(InRing(box.rooms[0].polygon, box.start.xy()));
  const World two = World::LoadAny(WorldPath("two_rooms.yaml"));
  ASSERT_EQ(two.rooms.size(), 2u);
  EXPECT_EQ(two.rooms[0].name, "A");
  EXPECT_EQ(two.rooms[1].name, "B");
  EXPECT_NEAR(RingAreaM2(two.rooms[0].polygon), 20.0, 1e-9);
  EXPECT_NEAR(RingAreaM2(two.rooms[1].polygon), 16.0, 1e-9);
  EXPECT_TRUE(InRing(two.rooms[0].polygon, two.start.xy()));
  EXPECT_FALSE(InRing(two.rooms[1].polygon, two.start.xy()));
  // A world without `rooms` has none.
  const std::string path = TempPath("no_rooms.yaml");
  WriteBytes(path, "start: [1, 1, 0]\nwalls: [{points: [[0, 0], [4, 0]]}]\n");
  EXPECT_TRUE(LoadYamlWorld(path).rooms.empty());
}

TEST(WorldTest, RoomPolygonsAreStoredCounterClockwise) {
  const std::string path = TempPath("rooms_orientation.yaml");
  WriteBytes(path,
            "start: [1, 1, 0]\nwalls: [{points: [[0, 0], [4, 0]]}]\n"
            "rooms:\n"
            "  - {name: cw, polygon: [[0, 0], [0, 4], [3, 4], [3, 2], [2, 2], [2, 0]]}\n"
            "  - {name: ccw, polygon: [[5, 0], [8, 0], [8, 3]]}\n"
            "  - {name: box, box: [10, 1, 12, 4]}\n");
  const World world = LoadYamlWorld(path);
  ASSERT_EQ(world.rooms.size(), 3u);
  const Ring2& cw = world.rooms[0].polygon;
  EXPECT_EQ(world.rooms[0].name, "cw");
  ASSERT_EQ(cw.size(), 6u);
  EXPECT_NEAR(RingAreaM2(cw), 10.0, 1e-9);  // reversed, so positive
  // The same vertices in the opposite order.
  const Ring2 given = {{0, 0}, {0, 4}, {3, 4}, {3, 2}, {2, 2}, {2, 0}};
  std::size_t start = 0;
  while (start < cw.size() && !cw[start].isApprox(given[0])) ++start;
  ASSERT_LT(start, cw.size());
  for (std::size_t k = 0; k < given.size(); ++k) {
    EXPECT_TRUE(cw[(start + cw.size() - k) % cw.size()].isApprox(given[k], 1e-12)) << k;
  }
  const Ring2& ccw = world.rooms[1].polygon;  // kept as given
  ASSERT_EQ(ccw.size(), 3u);
  EXPECT_TRUE(ccw[0].isApprox(Vec2(5, 0)));
  EXPECT_TRUE(ccw[1].isApprox(Vec2(8, 0)));
  EXPECT_TRUE(ccw[2].isApprox(Vec2(8, 3)));
  const Ring2& box = world.rooms[2].polygon;
  ASSERT_EQ(box.size(), 4u);
  EXPECT_NEAR(RingAreaM2(box), 6.0, 1e-9);
  EXPECT_TRUE(box[0].isApprox(Vec2(10, 1)));
  EXPECT_TRUE(box[2].isApprox(Vec2(12, 4)));
}

void ExpectYamlError(const std::string& name, const std::string& yaml,
                     const std::string& needle1, const std::string& needle2) {
  const std::string path = TempPath(name);
  WriteBytes(path, yaml);
  const std::string error = ErrorOf([&] { LoadYamlWorld(path); });
  ASSERT_FALSE(error.empty()) << name << " loaded";
  EXPECT_CONTAINS(error, path);
  EXPECT_CONTAINS(error, needle1);
  EXPECT_CONTAINS(error, needle2);
}

TEST(WorldTest, YamlErrorsNameTheFileAndTheKeyPath) {
  const std::string base = "start: [1, 1, 0]\nwalls: [{points: [[0, 0], [4, 0]]}]\n";
  ExpectYamlError("unknown.yaml",
                  base + "furniture:\n  - {type: box, center: [1, 1], size: [1, 1, 1]}\n"
                         "  - {type: box, center: [1, 1], sise: [1, 1, 1]}\n",
                  "furniture[1].sise: unknown key", "line 5");
  ExpectYamlError("unknown_top.yaml", base + "wall_hieght_m: 2\n", "wall_hieght_m: unknown key",
                  "line 3");
  ExpectYamlError("negative.yaml", "start: [1, 1, 0]\nwalls: [{points: [[0, 0], [4, 0]], thickness_m: -1}]\n",
                  "walls[0].thickness_m", "must be > 0");
  ExpectYamlError("type.yaml", base + "wall_height_m: tall\n", "wall_height_m", "expected a number");
  ExpectYamlError("missing.yaml", "walls: [{points: [[0, 0], [4, 0]]}]\n", "start",
                  "missing required key");
  ExpectYamlError("short.yaml", base + "doors: [{center: [2]}]\n", "doors[0].center",
                  "list of 2 numbers");
  ExpectYamlError("point.yaml", "start: [1, 1, 0]\nwalls: [{points: [[0, 0], [4, x]]}]\n",
                  "walls[0].points[1][1]", "expected a number");
  ExpectYamlError("kind.yaml", base + "furniture: [{type: sofa, center: [1, 1]}]\n",
                  "furniture[0].type", "sofa");
  ExpectYamlError("chair.yaml", base + "furniture: [{type: chair, center: [1, 1], seat_height_m: 0.5, back_height_m: 0.4}]\n",
                  "furniture[0].back_height_m", "seat_height_m");
  ExpectYamlError("door.yaml", base + "doors: [{center: [2, 1]}]\n", "doors[0].center",
                  "not on any wall");
  ExpectYamlError("closed.yaml", "start: [1, 1, 0]\nwalls: [{points: [[0, 0], [4, 0]], closed: true}]\n",
                  "walls[0].points", "at least 3 points");
  ExpectYamlError("bool.yaml", base + "floor: maybe\n", "floor", "true or false");
  ExpectYamlError("syntax.yaml", base + "doors: [{center: [2, 0]\n", "YAML syntax error", "line");
  ExpectYamlError("nowalls.yaml", "start: [1, 1, 0]\nwalls: []\n", "walls", "at least one wall");
  const std::string missing = TempPath("does_not_exist.yaml");
  EXPECT_CONTAINS(ErrorOf([&] { LoadYamlWorld(missing); }), missing);
}

TEST(WorldTest, BadRoomsAreErrorsNamingTheKeyPath) {
  const std::string base = "start: [1, 1, 0]\nwalls: [{points: [[0, 0], [4, 0]]}]\n";
  const std::string two = "rooms:\n  - {name: a, box: [0, 0, 1, 1]}\n"
                          "  - {name: b, polygon: [[1, 0], [2, 0], [2, 1]]}\n";
  ExpectYamlError("room_key.yaml", base + two + "  - {name: c, polgon: [[0, 0], [1, 0], [1, 1]]}\n",
                  "rooms[2].polgon: unknown key", "line 6");
  ExpectYamlError("room_dup.yaml", base + two + "  - {name: a, box: [5, 5, 6, 6]}\n",
                  "rooms[2].name: duplicate room name 'a'", "rooms[0]");
  ExpectYamlError("room_list.yaml", base + "rooms: {name: a}\n", "rooms", "expected a list");
  ExpectYamlError("room_map.yaml", base + "rooms: [[0, 0]]\n", "rooms[0]", "expected a map");
  ExpectYamlError("room_name.yaml", base + "rooms: [{box: [0, 0, 1, 1]}]\n", "rooms[0].name",
                  "missing required key");
  ExpectYamlError("room_empty_name.yaml", base + "rooms: [{name: '', box: [0, 0, 1, 1]}]\n",
                  "rooms[0].name", "must not be empty");
  ExpectYamlError("room_name_type.yaml", base + "rooms: [{name: [a], box: [0, 0, 1, 1]}]\n",
                  "rooms[0].name", "expected a string");
  ExpectYamlError("room_shape.yaml", base + "rooms: [{name: a}]\n", "rooms[0]",
                  "needs a polygon or a box");
  ExpectYamlError("room_both.yaml",
                  base + "rooms: [{name: a, box: [0, 0, 1, 1], polygon: [[0, 0], [1, 0], [1, 1]]}]\n",
                  "rooms[0]", "either polygon or box");
  ExpectYamlError("room_box_len.yaml", base + "rooms: [{name: a, box: [0, 0, 1]}]\n",
                  "rooms[0].box", "list of 4 numbers");
  ExpectYamlError("room_box_x.yaml", base + "rooms: [{name: a, box: [1, 0, 1, 1]}]\n",
                  "rooms[0].box", "x1 > x0");
  ExpectYamlError("room_box_y.yaml", base + "rooms: [{name: a, box: [0, 2, 1, 1]}]\n",
                  "rooms[0].box", "y1 > y0");
  ExpectYamlError("room_box_num.yaml", base + "rooms: [{name: a, box: [0, 0, wide, 1]}]\n",
                  "rooms[0].box[2]", "expected a number");
  ExpectYamlError("room_poly_type.yaml", base + "rooms: [{name: a, polygon: 3}]\n",
                  "rooms[0].polygon", "expected a list");
  ExpectYamlError("room_poly_short.yaml", base + "rooms: [{name: a, polygon: [[0, 0], [1, 0]]}]\n",
                  "rooms[0].polygon", "at least 3 vertices");
  ExpectYamlError("room_poly_num.yaml",
                  base + "rooms: [{name: a, polygon: [[0, 0], [1, 0], [1, y]]}]\n",
                  "rooms[0].polygon[2][1]", "expected a number");
  ExpectYamlError("room_poly_pt.yaml",
                  base + "rooms: [{name: a, polygon: [[0, 0], [1, 0, 2], [1, 1]]}]\n",
                  "rooms[0].polygon[1]", "list of 2 numbers");
  ExpectYamlError("room_poly_flat.yaml",
                  base + "rooms: [{name: a, polygon: [[0, 0], [1, 0], [2, 0]]}]\n",
                  "rooms[0].polygon", "area");
  ExpectYamlError("room_poly_cross.yaml",
                  base + "rooms: [{name: a, polygon: [[0, 0], [4, 4], [4, 0], [0, 1]]}]\n",
                  "rooms[0].polygon", "intersect");
  ExpectYamlError("room_poly_repeat.yaml",
                  base + "rooms: [{name: a, polygon: [[0, 0], [1, 0], [1, 0], [1, 1]]}]\n",
                  "rooms[0].polygon", "repeats");
}

TEST(WorldTest, LoadAnyRejectsAnUnknownFormat) {
  const std::string path = TempPath("world.xyz");
  WriteBytes(path, "1 2 3\n");
  const std::string error = ErrorOf([&] { World::LoadAny(path); });
  EXPECT_CONTAINS(error, path);
  EXPECT_CONTAINS(error, ".xyz");
}

// ---- PNG floor plans -------------------------------------------------------------------

// A 100 x 60 pixel room: a 2 pixel black border, white inside, optionally a 10 x 10
// black blob at rows 20-29, columns 60-69.
std::string WriteRoomPng(const std::string& name, bool blob) {
  const int w = 100, h = 60;
  std::vector<std::uint8_t> px(static_cast<std::size_t>(w * h), 255);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      if (r < 2 || r >= h - 2 || c < 2 || c >= w - 2) px[r * w + c] = 0;
      if (blob && r >= 20 && r < 30 && c >= 60 && c < 70) px[r * w + c] = 0;
    }
  }
  const std::string path = TempPath(name);
  WriteBytes(path, EncodePng(w, h, px));
  return path;
}

TEST(WorldTest, PngFloorPlanLoadsWithTheRightBounds) {
  const std::string path = WriteRoomPng("plan.png", false);
  const World world = World::LoadAny(path);  // default options: floor and ceiling
  EXPECT_EQ(world.name, "roomex_world_test_plan");
  ExpectBox(world.mesh.Bounds(), {0.0, 0.0, -0.1}, {5.0, 3.0, 2.7});
  EXPECT_NEAR(world.start.x_m, 2.5, 0.051);
  EXPECT_NEAR(world.start.y_m, 1.5, 0.051);

  FloorPlanOptions options;
  options.floor_and_ceiling = false;
  const World bare = LoadFloorPlanPng(path, options);
  // Top rows, bottom rows, and the two side runs merged over rows 2-57: 4 boxes.
  EXPECT_EQ(bare.mesh.triangles.size(), 4u * 12u);
  ExpectBox(bare.mesh.Bounds(), {0.0, 0.0, 0.0}, {5.0, 3.0, 2.6});
  // The inner face of the east wall is at x = 98 px = 4.9 m.
  EXPECT_NEAR(CastM(bare.mesh, {2.5, 1.5, 1.0}, Eigen::Vector3d::UnitX(), 10.0), 2.4, 1e-5);
  // North: rows 0-1 are the top, so the inner face is at y = 58 px = 2.9 m.
  EXPECT_NEAR(CastM(bare.mesh, {2.5, 1.5, 1.0}, Eigen::Vector3d::UnitY(), 10.0), 1.4, 1e-5);
}

TEST(WorldTest, PngSmallBlobsBecomeFurniture) {
  const std::string path = WriteRoomPng("blob.png", true);
  FloorPlanOptions options;
  options.floor_and_ceiling = false;
  const Eigen::Vector3d down = -Eigen::Vector3d::UnitZ();
  // The blob covers x 3.0-3.5 m, y (60-30)*0.05 = 1.5 to 2.0 m.
  const World walls = LoadFloorPlanPng(path, options);
  EXPECT_NEAR(CastM(walls.mesh, {3.25, 1.75, 5.0}, down, 10.0), 5.0 - 2.6, 1e-5);
  options.furniture_blobs = true;
  const World furnished = LoadFloorPlanPng(path, options);
  EXPECT_NEAR(CastM(furnished.mesh, {3.25, 1.75, 5.0}, down, 10.0), 5.0 - 0.75, 1e-5);
  EXPECT_NEAR(CastM(furnished.mesh, {0.05, 1.75, 5.0}, down, 10.0), 5.0 - 2.6, 1e-5);
  EXPECT_EQ(furnished.mesh.triangles.size(), 5u * 12u);
}

// Room 5 x 3 m with walls 0.1 m thick and a 0.5 m furniture blob at x 3.0-3.5, y 1.5-2.0.
// A seeded random start lands anywhere the robot fits, not only at the most open spot:
// different seeds give different starts, each at least the clearance from every wall and
// from the furniture, and the same seed gives the same start.
TEST(WorldTest, ASeededRandomStartIsAnywhereTheRobotFitsAndTheSameForTheSameSeed) {
  const std::string path = WriteRoomPng("random_start.png", true);
  FloorPlanOptions options;
  options.floor_and_ceiling = false;
  options.furniture_blobs = true;
  const Pose2 open = LoadFloorPlanPng(path, options).start;
  options.start_clearance_m = 0.4;
  std::vector<Pose2> starts;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    options.random_start_seed = seed;
    const Pose2 p = LoadFloorPlanPng(path, options).start;
    // Clear of the walls (inner faces at 0.1 and 4.9, 0.1 and 2.9) and of the blob.
    EXPECT_GE(std::min({p.x_m - 0.1, 4.9 - p.x_m, p.y_m - 0.1, 2.9 - p.y_m}), 0.4 - 0.051);
    const double dx = std::max({3.0 - p.x_m, 0.0, p.x_m - 3.5}),
                 dy = std::max({1.5 - p.y_m, 0.0, p.y_m - 2.0});
    EXPECT_GE(std::hypot(dx, dy), 0.4 - 0.051) << p.x_m << ", " << p.y_m;
    starts.push_back(p);
  }
  double spread = 0.0;  // how far the random starts lie from the most open spot
  for (const Pose2& p : starts) spread = std::max(spread, std::hypot(p.x_m - open.x_m, p.y_m - open.y_m));
  EXPECT_GT(spread, 1.0);
  options.random_start_seed = 5;
  const Pose2 again = LoadFloorPlanPng(path, options).start;
  EXPECT_EQ(again.x_m, starts[4].x_m);
  EXPECT_EQ(again.y_m, starts[4].y_m);
  options.start_clearance_m = 5.0;  // no spot that clear: an error naming the file
  EXPECT_CONTAINS(ErrorOf([&] { LoadFloorPlanPng(path, options); }), path);
}

TEST(WorldTest, UnreadablePngIsAnErrorNamingTheFile) {
  const std::string path = TempPath("garbage.png");
  WriteBytes(path, "this is not an image");
  EXPECT_CONTAINS(ErrorOf([&] { World::LoadAny(path); }), path);
  const std::string missing = TempPath("missing.png");
  EXPECT_CONTAINS(ErrorOf([&] { World::LoadAny(missing); }), missing);
}

// ---- meshes ----------------------------------------------------------------------------

TriangleMesh TestBox() {  // x 1-3, y 2-6, z 4-10
  TriangleMesh mesh;
  mesh.AddBox({2.0, 4.0, 7.0}, {2.0, 4.0, 6.0}, 0.0);
  return mesh;
}

TEST(WorldTest, BinaryStlLoadsAndIsShiftedToTheFloor) {
  const std::string path = TempPath("box.stl");
  WriteBytes(path, EncodeBinaryStl(TestBox(), "binary"));
  const World world = World::LoadAny(path);
  EXPECT_EQ(world.name, "roomex_world_test_box");
  EXPECT_EQ(world.mesh.triangles.size(), 12u);
  ExpectBox(world.mesh.Bounds(), {1.0, 2.0, 0.0}, {3.0, 6.0, 6.0});
  EXPECT_DOUBLE_EQ(world.start.x_m, 2.0);
  EXPECT_DOUBLE_EQ(world.start.y_m, 4.0);
  EXPECT_DOUBLE_EQ(world.wall_height_m, 6.0);
}

TEST(WorldTest, BinaryStlWhoseHeaderSaysSolidIsStillBinary) {
  const std::string path = TempPath("solid_binary.stl");
  WriteBytes(path, EncodeBinaryStl(TestBox(), "solid exported by a CAD tool"));
  const World world = LoadMesh(path, MeshOptions{});
  EXPECT_EQ(world.mesh.triangles.size(), 12u);
  ExpectBox(world.mesh.Bounds(), {1.0, 2.0, 0.0}, {3.0, 6.0, 6.0});
}

TEST(WorldTest, AsciiStlLoads) {
  const std::string path = TempPath("ascii.stl");
  WriteBytes(path, EncodeAsciiStl(TestBox()));
  const World world = LoadMesh(path, MeshOptions{});
  EXPECT_EQ(world.mesh.triangles.size(), 12u);
  ExpectBox(world.mesh.Bounds(), {1.0, 2.0, 0.0}, {3.0, 6.0, 6.0});
}

TEST(WorldTest, TruncatedOrBrokenStlIsAnErrorNamingTheFile) {
  const std::string path = TempPath("truncated.stl");
  std::string bytes = EncodeBinaryStl(TestBox(), "binary");
  bytes.resize(bytes.size() - 10);
  WriteBytes(path, bytes);
  std::string error = ErrorOf([&] { LoadMesh(path, MeshOptions{}); });
  EXPECT_CONTAINS(error, path);
  EXPECT_CONTAINS(error, "triangle 11");

  const std::string tiny = TempPath("tiny.stl");
  WriteBytes(tiny, "abc");
  EXPECT_CONTAINS(ErrorOf([&] { LoadMesh(tiny, MeshOptions{}); }), tiny);

  const std::string ascii = TempPath("cut_ascii.stl");
  std::string text = EncodeAsciiStl(TestBox());
  text.resize(text.size() / 2);
  WriteBytes(ascii, text);
  EXPECT_CONTAINS(ErrorOf([&] { LoadMesh(ascii, MeshOptions{}); }), ascii);

  const std::string nan = TempPath("nan.stl");
  WriteBytes(nan, "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 nan\n"
                 "vertex 0 1 0\nendloop\nendfacet\nendsolid x\n");
  error = ErrorOf([&] { LoadMesh(nan, MeshOptions{}); });
  EXPECT_CONTAINS(error, nan);
  EXPECT_CONTAINS(error, "line 5");
}

// A unit cube from 0 to 1 in x, 0 to 3 in y, 0 to 1 in z, written with quads, negative
// indices and v/vt/vn forms.
const char* kCubeObj =
    "# cube\no cube\n"
    "v 0 0 0\nv 1 0 0\nv 1 3 0\nv 0 3 0\nv 0 0 1\nv 1 0 1\nv 1 3 1\nv 0 3 1\n"
    "vt 0 0\nvn 0 0 1\n"
    "f 1 4 3 2\n"
    "f 5/1 6/1 7/1 8/1\n"
    "f 1/1/1 2/1/1 6/1/1 5/1/1\n"
    "f 2//1 3//1 7//1 6//1\n"
    "f -5 -1 -2 -6\n"     // 3 4 8 7
    "f -8 -4 -1 -5\n";    // 1 5 8 4

TEST(WorldTest, ObjLoadsWithFanTriangulationAndNegativeIndices) {
  const std::string path = TempPath("cube.obj");
  WriteBytes(path, kCubeObj);
  const World world = World::LoadAny(path);
  EXPECT_EQ(world.mesh.triangles.size(), 12u);
  ExpectBox(world.mesh.Bounds(), {0.0, 0.0, 0.0}, {1.0, 3.0, 1.0});
  EXPECT_DOUBLE_EQ(world.wall_height_m, 1.0);
}

TEST(WorldTest, YUpMeshesBecomeZUpAndAreScaled) {
  const std::string path = TempPath("cube_y_up.obj");
  WriteBytes(path, kCubeObj);
  MeshOptions options;
  options.up = MeshOptions::UpAxis::kY;
  options.scale = 2.0;
  const World world = LoadMesh(path, options);
  // (x, y, z) -> (x, -z, y), times 2: x 0-2, y -2-0, z 0-6.
  ExpectBox(world.mesh.Bounds(), {0.0, -2.0, 0.0}, {2.0, 0.0, 6.0});
  EXPECT_DOUBLE_EQ(world.wall_height_m, 6.0);
  EXPECT_DOUBLE_EQ(world.start.x_m, 1.0);
  EXPECT_DOUBLE_EQ(world.start.y_m, -1.0);
}

TEST(WorldTest, BadObjIsAnErrorNamingTheFileAndTheLine) {
  const std::string path = TempPath("bad.obj");
  WriteBytes(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n");
  std::string error = ErrorOf([&] { LoadMesh(path, MeshOptions{}); });
  EXPECT_CONTAINS(error, path);
  EXPECT_CONTAINS(error, "line 5");
  WriteBytes(path, "v 0 0 0\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n");
  error = ErrorOf([&] { LoadMesh(path, MeshOptions{}); });
  EXPECT_CONTAINS(error, "line 2");
  WriteBytes(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n");
  EXPECT_CONTAINS(ErrorOf([&] { LoadMesh(path, MeshOptions{}); }), "out of range");
  WriteBytes(path, "v 0 0 0\nv 1 0 0\n");
  EXPECT_CONTAINS(ErrorOf([&] { LoadMesh(path, MeshOptions{}); }), "no triangles");
}

// Bounded by design: a world over its budget is an error naming the file and what is
// wrong, found before anything is sized by it.
std::string BoxWorldYaml(const std::string& extra_wall, const std::string& furniture = "") {
  return "start: [2, 2, 0]\nwalls:\n  - points: [[0, 0], [4, 0], [4, 4], [0, 4]]\n"
         "    closed: true\n" + extra_wall + (furniture.empty() ? "" : "furniture:\n" + furniture);
}

TEST(WorldBudgetTest, FarCoordinatesHugeThicknessAndHugeFurnitureAreRefused) {
  const std::pair<std::string, std::string> cases[] = {
      {"far_point", BoxWorldYaml("  - points: [[0, 0], [1000000, 0]]\n")},
      {"farther_point", BoxWorldYaml("  - points: [[0, 0], [1e30, 0]]\n")},
      {"thick_wall", BoxWorldYaml("  - points: [[0, 0], [1, 0]]\n    thickness_m: 1000000\n")},
      {"huge_furniture", BoxWorldYaml("", "  - {type: box, center: [2, 2], size: [1e9, 1, 1]}\n")},
  };
  for (const auto& [name, yaml] : cases) {
    const std::string path = TempPath("budget_" + name + ".yaml");
    WriteBytes(path, yaml);
    const std::string error = ErrorOf([&] { World::LoadAny(path); });
    EXPECT_CONTAINS(error, path);
    EXPECT_TRUE(error.find("beyond the world extent") != std::string::npos ||
                error.find("must be") != std::string::npos)
        << name << ": " << error;
  }
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  EXPECT_LT(ru.ru_maxrss, 1024L * 1024L) << "peak RSS in KiB";
}

TEST(WorldBudgetTest, AMeshWithOneFarVertexIsRefused) {
  TriangleMesh mesh;
  mesh.AddBox({2, 2, 1}, {4, 4, 2}, 0.0);
  mesh.vertices.push_back({1e6, 0, 0});
  mesh.triangles.push_back({0, 1, static_cast<std::uint32_t>(mesh.vertices.size() - 1)});
  const std::string path = TempPath("budget_far_vertex.stl");
  WriteBytes(path, EncodeBinaryStl(mesh, "far vertex"));
  EXPECT_CONTAINS(ErrorOf([&] { World::LoadAny(path); }), "beyond the world extent");
}

// A PNG of `w` x `h` pixels whose IHDR is right but whose image data is a stub: the size
// alone must be refused before OpenCV decodes (and allocates) anything.
std::string PngHeaderOnly(std::uint32_t w, std::uint32_t h) {
  std::string png = EncodePng(2, 2, {255, 255, 255, 255});
  for (int i = 0; i < 4; ++i) {
    png[16 + i] = static_cast<char>((w >> (24 - 8 * i)) & 0xFF);
    png[20 + i] = static_cast<char>((h >> (24 - 8 * i)) & 0xFF);
  }
  return png;
}

TEST(WorldBudgetTest, AHugeDeclaredFloorPlanIsRefusedBeforeDecoding) {
  const std::string path = TempPath("budget_32000.png");
  WriteBytes(path, PngHeaderOnly(32000, 32000));
  const std::string error = ErrorOf([&] { World::LoadAny(path); });
  EXPECT_CONTAINS(error, path);
  EXPECT_CONTAINS(error, "32000 x 32000 pixels");
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  EXPECT_LT(ru.ru_maxrss, 1024L * 1024L) << "peak RSS in KiB";
}

TEST(WorldBudgetTest, ABmpNamedPngAndATinyPlanAreRefused) {
  const std::string bmp = TempPath("budget_bmp.png");
  WriteBytes(bmp, std::string("BM") + std::string(60, '\0'));
  EXPECT_CONTAINS(ErrorOf([&] { World::LoadAny(bmp); }), "not a PNG file");
  const std::string tiny = TempPath("budget_1x1.png");
  WriteBytes(tiny, EncodePng(1, 1, {255}));
  EXPECT_CONTAINS(ErrorOf([&] { World::LoadAny(tiny); }), "nothing to explore");
}

TEST(WorldBudgetTest, ACheckerboardFloorPlanStopsAtTheTriangleBudget) {
  const int n = 1200;  // 1.44 M pixels, half of them single-pixel walls: 8.6 M triangles
  std::vector<std::uint8_t> px(static_cast<std::size_t>(n) * n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) px[static_cast<std::size_t>(y) * n + x] = ((x + y) % 2) ? 255 : 0;
  const std::string path = TempPath("budget_checkerboard.png");
  WriteBytes(path, EncodePng(n, n, px));
  const std::string error = ErrorOf([&] { World::LoadAny(path); });
  EXPECT_CONTAINS(error, path);
  EXPECT_CONTAINS(error, "triangles");
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  EXPECT_LT(ru.ru_maxrss, 1024L * 1024L) << "peak RSS in KiB";
}

}  // namespace
}  // namespace roomex::sim

// A simulated world: a triangle mesh (world frame, z up, floor at z = 0) plus what the
// simulation needs to know about it (where the robot starts, how tall walls are).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "stages/types.h"

namespace roomex::sim {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  void Append(const TriangleMesh& other);
  // An axis-aligned box [min, max] rotated by yaw about its centre's vertical axis.
  void AddBox(const Eigen::Vector3d& center, const Eigen::Vector3d& size, double yaw_rad);
  Eigen::AlignedBox3d Bounds() const;
};

struct FloorPlanOptions {
  double resolution_m = 0.05;     // metres per pixel
  double wall_height_m = 2.6;     // walls are extruded to this
  int free_threshold = 250;       // pixels above this are free
  bool furniture_blobs = false;   // small obstacle blobs become furniture
  double furniture_max_area_m2 = 2.0;  // blobs up to this area are furniture
  double furniture_height_m = 0.75;    // furniture is extruded to this
  bool floor_and_ceiling = true;  // add floor and ceiling planes
  // Where the robot starts. 0: the free pixel farthest from obstacles in the largest free
  // region (see sim/world_png.cc). Otherwise a free pixel of that region drawn at random
  // with this seed among those at least start_clearance_m from any wall or furniture:
  // a robot may start anywhere it fits, among furniture too.
  unsigned random_start_seed = 0;
  double start_clearance_m = 0.45;
};
// An OctoMap (.bt/.ot) as a world. The heights are above the floor the loader finds; the
// body band and radius should match the sim::RobotOptions the world is driven with.
struct OctoMapWorldOptions {
  double robot_radius_m = 0.3;   // the start needs more clearance than this
  double body_min_m = 0.05;      // body band, bottom (RobotOptions::clearance_m)
  double body_max_m = 1.5;       // body band, top (RobotOptions::height_m)
  // A column of the map is drivable when at least this share of its body band is known
  // free (and none of it occupied); real maps have scattered unknown voxels even where
  // the sensor passed, so 1.0 (every voxel known) cuts a scanned corridor into pieces.
  double min_known_free_fraction = 0.5;
  double scanner_min_m = 0.6;    // the start's column is known free over
  double scanner_max_m = 1.2;    //   [scanner_min_m, scanner_max_m]
  double wall_height_percentile = 0.99;  // of the occupied volume above the floor
  // Merge runs of equal leaves into one box (fewer triangles, no hidden inner faces).
  bool merge_runs = true;
  void Validate() const;  // throws std::invalid_argument naming the field
};
// Where the robot may not drive although the mesh has nothing there (space the world's
// map does not know to be free): a 2D raster in the world frame. Empty: no such area.
struct KeepOutMap {
  Vec2 origin_world = Vec2::Zero();  // lower-left corner of cell (0, 0)
  double resolution_m = 0.0;         // cell edge
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> blocked;  // row-major (iy * width + ix); 1: keep out
  bool empty() const { return blocked.empty(); }
  // True in a blocked cell and, for a non-empty map, everywhere outside the raster (the
  // map knows nothing there); false everywhere for an empty map.
  bool Blocked(const Vec2& p_world) const;
};
struct MeshOptions {
  enum class UpAxis { kZ, kY };
  UpAxis up = UpAxis::kZ;         // which mesh axis points up
  double scale = 1.0;             // multiply coordinates (e.g. 0.001 for millimetres)
};
// A room of the true world (ground truth for scoring room detection), if the world
// file names its rooms.
struct TrueRoom {
  std::string name;
  Ring2 polygon;  // counter-clockwise, world x-y
};

struct World {
  std::string name;
  TriangleMesh mesh;
  Pose2 start;                  // where the robot starts
  double wall_height_m = 2.6;   // walls and ceiling height
  std::vector<TrueRoom> rooms;  // empty unless the world file lists them
  // Area the robot must not enter at body height (sim::Robot blocks it); empty unless
  // the world comes from a map with unknown space (OctoMap).
  KeepOutMap keep_out;
  // What the loader found and chose (one or two human-readable lines), or empty.
  std::string note;
  // Dispatches on the extension (.yaml/.yml, .png, .stl/.obj, .bt/.ot). Throws
  // std::runtime_error naming `path` (and the line or key) on bad input.
  static World LoadAny(const std::string& path, const FloorPlanOptions& png = {},
                       const MeshOptions& mesh = {}, const OctoMapWorldOptions& octomap = {});
};

// The budget every world is held to, checked before anything is sized by it: a world
// lies within kMaxWorldExtentM of the origin (a 20 km square) and has at most
// kMaxWorldTriangles triangles; a floor plan has at most kMaxFloorPlanPixels pixels.
inline constexpr double kMaxWorldExtentM = 10000.0;
inline constexpr std::size_t kMaxWorldTriangles = 4000000;
inline constexpr double kMaxFloorPlanPixels = 25e6;  // 5000 x 5000 (250 x 250 m at 5 cm)
// Throws std::runtime_error naming `path` when `world` is over the budget or its start is
// not a finite point inside its extent.
void CheckWorldBudget(const std::string& path, const World& world);

// Loaders, one per format. Each throws std::runtime_error naming the file.
World LoadYamlWorld(const std::string& path);
World LoadFloorPlanPng(const std::string& path, const FloorPlanOptions& options);
World LoadMesh(const std::string& path, const MeshOptions& options);
// An OctoMap OcTree, binary (.bt) or full (.ot): occupied leaves become boxes, the floor
// is moved to z = 0, the start is chosen in known free space (see sim/world_octomap.cc).
World LoadOctoMapWorld(const std::string& path, const OctoMapWorldOptions& options);

}  // namespace roomex::sim

// A simulated world: a triangle mesh (world frame, z up, floor at z = 0) plus what the
// simulation needs to know about it (where the robot starts, how tall walls are).
#pragma once

#include <Eigen/Core>
#include <array>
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
  // Dispatches on the extension (.yaml/.yml, .png, .stl/.obj). Throws
  // std::runtime_error naming `path` (and the line or key) on bad input.
  static World LoadAny(const std::string& path, const FloorPlanOptions& png = {},
                       const MeshOptions& mesh = {});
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

}  // namespace roomex::sim

// SVG figures, like the paper's Fig. 6: the exploration polygon (blue), real edges
// (dark), jump edges (red), candidates (asterisks), the chosen goal (red circle), the
// robot's path and the numbered scan positions, over the true world in grey.
#pragma once

#include <string>
#include <vector>

#include "stages/nbv2d.h"
#include "stages/polygon.h"
#include "stages/rooms.h"
#include "stages/types.h"

namespace roomex::io {

struct ExplorationFigure {
  std::string title;
  std::vector<Eigen::AlignedBox2d> context_boxes;  // true world obstacles (grey), optional
  std::vector<PolygonWithHoles2> explored;
  std::vector<std::pair<Segment2, EdgeKind>> boundary;
  std::vector<JumpEdge> jump_edges;
  std::vector<Candidate> candidates;
  int chosen = -1;
  std::vector<Vec2> robot_path;
  std::vector<Vec2> scan_positions;
  std::vector<Room> rooms;          // each filled in its own colour, labelled by id
};

// Throws std::runtime_error naming the path if it cannot be written.
void WriteExplorationSvg(const std::string& path, const ExplorationFigure& figure);

// A top view of the true rooms, each filled by a share in [0, 1] (red at 0.5 or less,
// shading to green at 1) and labelled with its name and the share in percent, under a
// title; a room with a negative share is drawn grey and unlabelled. Throws
// std::runtime_error naming the path if it cannot be written.
struct ShadedRoom {
  std::string name;
  Ring2 polygon;
  double share = -1.0;
};
void WriteRoomShareSvg(const std::string& path, const std::string& title,
                       const std::vector<ShadedRoom>& rooms);

// Top views side by side, one panel each (say, the map placed by the odometry's poses and
// the same scans placed by the registered ones): points at scanner height and the scan
// positions joined in order, all panels at one scale. Throws std::runtime_error naming
// the path if it cannot be written.
struct PointMapPanel {
  std::string title;
  std::vector<Vec2> points_world;
  std::vector<Vec2> scan_positions;
};
void WritePointMapsSvg(const std::string& path, const std::string& title,
                       const std::vector<PointMapPanel>& panels);

}  // namespace roomex::io

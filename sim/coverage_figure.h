// The coverage figure: a top-view PNG of which surface samples a model covered.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/surface_samples.h"
#include "sim/world.h"
#include "stages/types.h"

namespace roomex::sim {

struct CoverageFigureOptions {
  double pixel_m = 0.05;    // pixel edge in the world (raised for very large worlds)
  double margin_m = 0.5;    // space around the mesh's bounds
  double wall_z_m = 1.2;    // walls are drawn where the mesh crosses this height
  // Draw only samples between the floor (z = 0) and the ceiling (world.wall_height_m),
  // which leaves out the outer faces of the floor and ceiling slabs.
  bool between_floor_and_ceiling = true;
  void Validate() const;
};

// A top-view PNG: per pixel, the samples above it and its 8 neighbours (only those with
// seeable[i] != 0 when `seeable` is given, e.g. the oracle's covered samples, so that
// the picture shows what a planner missed that some position could see) coloured green
// when all are covered, shading to red where half or more are missed; walls (the mesh
// at wall_z_m) dark grey on top, `marks` (e.g. scan positions) as blue dots, a caption
// with the covered share of the drawn samples. Throws std::invalid_argument on
// mismatched sizes, std::runtime_error naming `path` when the file cannot be written.
void WriteCoverageFigure(const std::string& path, const World& world,
                         const SurfaceSamples& samples, const std::vector<std::uint8_t>& covered,
                         const std::vector<Vec2>& marks = {},
                         const std::vector<std::uint8_t>& seeable = {},
                         const CoverageFigureOptions& options = {});

}  // namespace roomex::sim

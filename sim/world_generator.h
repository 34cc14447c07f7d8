// Seeded office floors of any size, for the scale benchmark (issue 12): offices of varied
// widths and depths on both sides of parallel corridors, a spine corridor joining the
// corridors through doors, some halls (two slots, two doors) and open areas (an opening
// wider than λ), doors between neighbouring offices, furniture, and the true rooms for
// scoring. The result is the YAML of sim/world_yaml.cc, so it loads like any world.
//
// Layout (metres, wall centrelines): the spine corridor is x in [0, 2.2] over the whole
// floor; bands of [south offices | corridor | north offices] are stacked along y, each
// corridor reached from the spine by a door; every office opens onto its corridor by a
// door (or, for an open area, a wide opening). Furniture stands in the back half of each
// office, away from its door, so that no door is blocked.
#pragma once

#include <cstdint>
#include <string>

namespace roomex::sim {

struct GeneratorOptions {
  int rooms = 16;            // offices, halls and open areas (corridors come on top)
  std::uint32_t seed = 1;
  double hall_probability = 0.08;       // a room takes two slots and has two doors
  double open_area_probability = 0.05;  // a room opens onto its corridor wider than λ
  double side_door_probability = 0.15;  // a door to the next room of the row
  bool furniture = true;
  void Validate() const;  // throws std::invalid_argument naming the field
};

// The largest floor the generator makes: about 24,000 m^2, within every world budget.
inline constexpr int kMaxGeneratedRooms = 1024;

struct GeneratedFloor {
  std::string yaml;        // a world in the format of sim/world_yaml.cc
  int rooms = 0;           // offices, halls and open areas
  int corridors = 0;       // the spine and one corridor per band
  double width_m = 0.0;    // outer wall centreline, x
  double height_m = 0.0;   // outer wall centreline, y
};

// The same options give the same floor, byte for byte, on every machine (the random
// numbers come from std::mt19937's exactly specified sequence, not from a library's
// distributions).
GeneratedFloor GenerateOfficeFloor(const GeneratorOptions& options);

}  // namespace roomex::sim

#include "apps/world.h"

#include <iostream>
#include <string>

#include "apps/flags.h"
#include "io/formats/atomic_file.h"
#include "sim/world_generator.h"

namespace roomex::app {

int WorldMain(int argc, char** argv) {
  sim::GeneratorOptions o;
  std::string out;
  bool quiet = false, furniture = true;
  FlagReader f("world generate",
               "Writes a seeded office floor: rooms of varied sizes on both sides of "
               "corridors joined by a spine corridor, some halls and open areas, doors "
               "narrower than the doorway length, furniture, and the true rooms for "
               "scoring. The same --rooms and --seed give the same file.");
  f.Int("--rooms", "N", "rooms (offices, halls, open areas; corridors come on top; default 16)",
        2, sim::kMaxGeneratedRooms, &o.rooms)
      .Int("--seed", "S", "seed of the layout (default 1)", 0, 4294967295L, &o.seed)
      .String("--out", "FILE.yaml", "where the world goes", &out)
      .Required()
      .Switch("--no-furniture", "empty rooms", &furniture, false)
      .Switch("--quiet", "no summary line", &quiet);
  if (!f.Parse(argc, argv, 3)) return 0;
  o.furniture = furniture;
  return f.Run([&] {
    const sim::GeneratedFloor floor = sim::GenerateOfficeFloor(o);
    io::WriteFileAtomic(out, floor.yaml);
    if (!quiet)
      std::cout << out << ": " << floor.rooms << " rooms and " << floor.corridors
                << " corridors on " << floor.width_m << " m x " << floor.height_m << " m\n";
    return 0;
  });
}

}  // namespace roomex::app

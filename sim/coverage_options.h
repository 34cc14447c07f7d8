// Options shared by surface sampling (sim/surface_samples.h), the coverage scorer
// (sim/coverage.h) and the oracle (sim/coverage_oracle.h).
#pragma once

#include <vector>

namespace roomex::sim {

struct CoverageOptions {
  double samples_per_m2 = 400.0;  // surface samples per square metre (about 0.05 m apart)
  double tolerance_m = 0.04;      // a sample is covered when a model point is within this
  // Tolerances of Curve(), in metres; each > 0. Curve() reports them in ascending order.
  std::vector<double> curve_tolerances_m = {0.02, 0.04, 0.1, 0.2};
  // Drop samples that lie inside, or flush against, another closed solid of the mesh:
  // the bottom of a wall standing on the floor slab, wall ends buried in the wall they
  // meet, box bottoms on the floor. No sensor can ever see them.
  bool drop_buried = true;
  double buried_probe_m = 0.002;  // a sample is tested this far in front of its face
  // A point more than this behind the face of a closed solid (inside it) does not cover
  // the face: without it the points on a floor would cover the underside of the 0.1 m
  // floor slab at 0.2 m, and those inside a room the outside of its 0.12 m walls.
  double behind_m = 0.02;
  unsigned seed = 1;              // seed of the sample positions
  // Throws std::invalid_argument naming the field.
  void Validate() const;
  // The smallest and the largest of tolerance_m and curve_tolerances_m.
  double MinToleranceM() const;
  double MaxToleranceM() const;
};

}  // namespace roomex::sim

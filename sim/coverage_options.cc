// Validation and tolerance range of CoverageOptions (sim/coverage_options.h).
#include "sim/coverage_options.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "stages/types.h"

namespace roomex::sim {
namespace {

constexpr double kMaxToleranceM = 5.0;

}  // namespace

void CoverageOptions::Validate() const {
  RequireOption(std::isfinite(samples_per_m2) && samples_per_m2 > 0.0 && samples_per_m2 <= 1e6,
                "coverage.samples_per_m2", "must be in (0, 1e6]");
  RequireOption(std::isfinite(tolerance_m) && tolerance_m > 0.0 && tolerance_m <= kMaxToleranceM,
                "coverage.tolerance_m", "must be in (0, 5]");
  for (std::size_t i = 0; i < curve_tolerances_m.size(); ++i) {
    const double t = curve_tolerances_m[i];
    RequireOption(std::isfinite(t) && t > 0.0 && t <= kMaxToleranceM, "coverage.curve_tolerances_m",
                  "[" + std::to_string(i) + "] must be in (0, 5]");
  }
  RequireOption(std::isfinite(buried_probe_m) && buried_probe_m > 0.0 && buried_probe_m <= 0.05,
                "coverage.buried_probe_m", "must be in (0, 0.05]");
  RequireOption(std::isfinite(behind_m) && behind_m >= 0.0 && behind_m <= kMaxToleranceM,
                "coverage.behind_m", "must be in [0, 5]");
}

double CoverageOptions::MinToleranceM() const {
  double t = tolerance_m;
  for (double c : curve_tolerances_m) t = std::min(t, c);
  return t;
}

double CoverageOptions::MaxToleranceM() const {
  double t = tolerance_m;
  for (double c : curve_tolerances_m) t = std::max(t, c);
  return t;
}

}  // namespace roomex::sim

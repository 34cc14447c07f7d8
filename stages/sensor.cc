#include "stages/sensor.h"

#include <algorithm>
#include <cmath>

#include "stages/types.h"

#include <cmath>
#include <stdexcept>

namespace roomex {
namespace {
// Steps from lo to hi; in double, so a tiny step cannot overflow the count (Validate
// bounds it first).
double StepCount(double lo, double hi, double step) {
  return std::floor((hi - lo) / step + 1e-9) + 1;
}
std::vector<double> Steps(double lo, double hi, double step, bool drop_wrap) {
  std::vector<double> out;
  const double count = StepCount(lo, hi, step);
  const int n = count > 0 && count <= 1e7 ? static_cast<int>(count) : 0;
  for (int i = 0; i < n; ++i) out.push_back(lo + i * step);
  // A full turn would repeat its first direction at the end.
  if (drop_wrap && out.size() > 1 && std::abs(out.back() - out.front() - 360.0) < 1e-9)
    out.pop_back();
  return out;
}
}  // namespace

std::vector<double> SensorOptions::Elevations() const {
  if (!beam_elevations_deg.empty()) return beam_elevations_deg;
  return Steps(elevation_min_deg, elevation_max_deg, elevation_step_deg, false);
}

std::vector<double> SensorOptions::Azimuths() const {
  return Steps(azimuth_min_deg, azimuth_max_deg, azimuth_step_deg, true);
}

double SensorOptions::AngularStepRad() const {
  double step_deg = std::max(azimuth_step_deg, elevation_step_deg);
  if (!beam_elevations_deg.empty()) {
    std::vector<double> e = beam_elevations_deg;
    std::sort(e.begin(), e.end());
    double gap = 0.0;
    for (std::size_t i = 1; i < e.size(); ++i) gap = std::max(gap, e[i] - e[i - 1]);
    step_deg = std::max(azimuth_step_deg, gap);
  }
  return step_deg * M_PI / 180.0;
}

void SensorOptions::Validate() const {
  RequireOption(mount_height_m > 0.0 && mount_height_m < 10.0, "sensor.mount_height_m", "must be in (0, 10)");
  RequireOption(min_range_m >= 0.0, "sensor.min_range_m", "must be >= 0");
  RequireOption(max_range_m > min_range_m, "sensor.max_range_m", "must be > min_range_m");
  RequireOption(range_noise_sigma_m >= 0.0 && range_noise_sigma_m < 1.0, "sensor.range_noise_sigma_m",
          "must be in [0, 1)");
  RequireOption(azimuth_step_deg > 0.0 && azimuth_step_deg <= 90.0, "sensor.azimuth_step_deg",
          "must be in (0, 90]");
  RequireOption(azimuth_max_deg > azimuth_min_deg && azimuth_max_deg - azimuth_min_deg <= 360.0, "sensor.azimuth_max_deg", "must be > azimuth_min_deg and span at most 360");
  RequireOption(elevation_step_deg > 0.0, "sensor.elevation_step_deg", "must be > 0");
  RequireOption(elevation_min_deg >= -90.0 && elevation_max_deg <= 90.0 &&
              elevation_max_deg >= elevation_min_deg, "sensor.elevation_min_deg", "elevations must satisfy -90 <= min <= max <= 90");
  for (double e : beam_elevations_deg)
    RequireOption(e >= -90.0 && e <= 90.0, "sensor.beam_elevations_deg", "every beam must be in [-90, 90]");
  // The beam budget: every scan the simulator takes and every 3D view scored is this
  // many rays. 4 M rays is a 0.1 x 0.1 degree scanner over the full sphere.
  RequireOption(beam_elevations_deg.size() <= 100000, "sensor.beam_elevations_deg",
                "at most 100000 beams (got " + std::to_string(beam_elevations_deg.size()) + ")");
  const double azimuths = StepCount(azimuth_min_deg, azimuth_max_deg, azimuth_step_deg);
  const double elevations =
      beam_elevations_deg.empty()
          ? StepCount(elevation_min_deg, elevation_max_deg, elevation_step_deg)
          : static_cast<double>(beam_elevations_deg.size());
  RequireOption(azimuths * elevations <= 4e6, "sensor.azimuth_step_deg",
                "with sensor.elevation_step_deg (or beam_elevations_deg) gives " +
                    std::to_string(static_cast<long long>(std::min(azimuths * elevations, 9e18))) +
                    " rays a scan, more than the budget of 4000000 (about 48 MB a scan)");
}

}  // namespace roomex

// The scanner's geometry: what it can see. Shared by the planners (range, field of
// view) and the simulator (which rays to cast). Loaded from configs/sensors/*.yaml.
#pragma once

#include <string>
#include <vector>

#include "stages/types.h"

namespace roomex {

struct SensorOptions {
  enum class Model {
    kSpinning,  // beams at fixed elevations, rotating about the sensor's z axis
    kPanTilt,   // a planar scanner (scan plane = sensor x-y) nodded about its y axis
  };
  std::string name = "scanner360";   // human-readable name
  Model model = Model::kSpinning;    // how the beams are arranged
  double mount_height_m = 1.0;       // sensor origin above the floor
  double min_range_m = 0.3;          // returns closer than this are dropped
  double max_range_m = 30.0;         // returns farther than this are dropped
  double range_noise_sigma_m = 0.005;  // Gaussian range noise (simulation)
  double azimuth_min_deg = -180.0;   // horizontal field of view, start
  double azimuth_max_deg = 180.0;    // horizontal field of view, end (exclusive at 360)
  double azimuth_step_deg = 0.5;     // horizontal angular step
  // Spinning: beam elevations. Either an explicit list or min/max/step.
  std::vector<double> beam_elevations_deg;  // if non-empty, overrides min/max/step
  double elevation_min_deg = -60.0;  // lowest beam (spinning) or lowest tilt (pan-tilt)
  double elevation_max_deg = 70.0;   // highest beam (spinning) or highest tilt (pan-tilt)
  double elevation_step_deg = 1.0;   // beam or tilt step

  // Every elevation (spinning) or tilt (pan-tilt) angle in degrees, ascending.
  std::vector<double> Elevations() const;
  // Every azimuth in degrees.
  std::vector<double> Azimuths() const;
  // The coarser of the horizontal and vertical steps between beams, in radians (for an
  // explicit beam list, its widest gap): what sets the spacing of the points on a surface.
  double AngularStepRad() const;
  // Throws std::invalid_argument naming the field when a value is out of range.
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("name", name);
    v("model", model);
    v("mount_height_m", mount_height_m);
    v("min_range_m", min_range_m);
    v("max_range_m", max_range_m);
    v("range_noise_sigma_m", range_noise_sigma_m);
    v("azimuth_min_deg", azimuth_min_deg);
    v("azimuth_max_deg", azimuth_max_deg);
    v("azimuth_step_deg", azimuth_step_deg);
    v("beam_elevations_deg", beam_elevations_deg);
    v("elevation_min_deg", elevation_min_deg);
    v("elevation_max_deg", elevation_max_deg);
    v("elevation_step_deg", elevation_step_deg);
  }
  void Validate() const;
};
inline std::vector<EnumChoice<SensorOptions::Model>> EnumChoices(SensorOptions::Model) {
  return {{"spinning", SensorOptions::Model::kSpinning}, {"pan_tilt", SensorOptions::Model::kPanTilt}};
}

}  // namespace roomex

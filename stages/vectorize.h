// Vectorize (paper section 2, eq. 1-2): group a range profile into straight segments.
// PPHT (OpenCV HoughLinesP) gives seed lines; points within delta_rho of a seed (eq. 1)
// form a group, split where the profile is not contiguous; each group is fitted by
// least squares in (rho, alpha) (eq. 2) and trimmed at its extreme points.
#pragma once

#include <vector>

#include "stages/slice.h"
#include "stages/types.h"

namespace roomex {

struct LineSegment {
  Segment2 seg;            // endpoints in the world plane (first -> last direction)
  double rho_m = 0.0;      // normal distance of the line from the profile origin
  double alpha_rad = 0.0;  // angle of the line's normal to the world x axis
  int first_k = 0;         // first profile direction in the group (circular order)
  int last_k = 0;          // last profile direction in the group
  int num_points = 0;      // points in the group
  double rms_m = 0.0;      // root mean square of delta_rho over the group
};

struct VectorizeOptions {
  double delta_rho_m = 0.05;         // Δρ: grouping distance of eq. 1
  double pixel_m = 0.025;            // raster cell size for the Hough transform
  double hough_theta_deg = 0.5;      // Hough angular resolution
  int hough_votes = 12;              // Hough accumulator threshold (pixels)
  double hough_min_length_m = 0.25;  // shortest seed line
  double hough_max_gap_m = 0.25;     // gap bridged within a seed line
  int min_points = 5;                // fewest points in a segment
  double min_length_m = 0.15;        // shortest segment kept
  double max_point_gap_m = 0.35;     // consecutive points farther apart split a group
  // Every field, by its config key (io/config reads them through this; a test checks
  // that the list covers the whole struct).
  template <typename Visitor>
  void VisitFields(Visitor&& v) {
    v("delta_rho_m", delta_rho_m);
    v("pixel_m", pixel_m);
    v("hough_theta_deg", hough_theta_deg);
    v("hough_votes", hough_votes);
    v("hough_min_length_m", hough_min_length_m);
    v("hough_max_gap_m", hough_max_gap_m);
    v("min_points", min_points);
    v("min_length_m", min_length_m);
    v("max_point_gap_m", max_point_gap_m);
  }
  void Validate() const;
};

struct Segments {
  std::vector<LineSegment> lines;    // sorted by first_k
  StageStatus status = StageStatus::kOk;
};

// Fits the line of eq. 2 (total least squares in polar form) to world points; returns
// rho >= 0 relative to `origin`, and the RMS of eq. 1 residuals.
void FitLinePolar(const std::vector<Vec2>& points, const Vec2& origin, double* rho_m,
                  double* alpha_rad, double* rms_m);

class Vectorize {
 public:
  explicit Vectorize(const VectorizeOptions& options);
  Segments Run(const RangeProfile& profile) const;
  const VectorizeOptions& options() const { return options_; }

 private:
  VectorizeOptions options_;
};

}  // namespace roomex

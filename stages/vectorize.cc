#include "stages/vectorize.h"

#include "stages/types.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace roomex {
namespace {

struct Line {
  double rho_m;    // relative to the profile origin
  double alpha_rad;
  Vec2 normal() const { return {std::cos(alpha_rad), std::sin(alpha_rad)}; }
  Vec2 direction() const { return {-std::sin(alpha_rad), std::cos(alpha_rad)}; }
};

// delta_rho_k of eq. 1 for a return (d_k, theta_k) around the profile origin.
double DeltaRho(const Line& l, double d_k, double theta_k) {
  return std::abs(d_k * std::cos(l.alpha_rad - theta_k) - l.rho_m);
}

// Where the ray of direction k meets the line; the projection of the return when the
// ray grazes the line (keeps endpoints on their own rays, so P_i stays star-shaped).
Vec2 EndpointOnLine(const Line& l, const RangeProfile& p, int k, double max_shift_m) {
  const double th = p.AngleRad(k);
  const Vec2 u(std::cos(th), std::sin(th));
  const double nu = l.normal().dot(u);
  if (nu > 1e-3) {
    const double s = l.rho_m / nu;
    if (std::abs(s - p.range_m[k]) <= max_shift_m) return p.origin_world + s * u;
  }
  const Vec2 q = p.PointWorld(k) - p.origin_world;
  return p.origin_world + q - (l.normal().dot(q) - l.rho_m) * l.normal();
}
}  // namespace

void FitLinePolar(const std::vector<Vec2>& points, const Vec2& origin, double* rho_m,
                  double* alpha_rad, double* rms_m) {
  const double n = static_cast<double>(points.size());
  Vec2 mean = Vec2::Zero();
  for (const Vec2& p : points) mean += p - origin;
  mean /= n;
  double sxx = 0, syy = 0, sxy = 0;
  for (const Vec2& p : points) {
    const Vec2 d = p - origin - mean;
    sxx += d.x() * d.x();
    syy += d.y() * d.y();
    sxy += d.x() * d.y();
  }
  // Minimiser of eq. 2: sum (x cos a + y sin a - rho)^2.
  double alpha = 0.5 * std::atan2(-2.0 * sxy, syy - sxx);
  double rho = mean.x() * std::cos(alpha) + mean.y() * std::sin(alpha);
  if (rho < 0) {
    rho = -rho;
    alpha += kPi;
  }
  if (alpha > kPi) alpha -= 2 * kPi;
  double ss = 0;
  for (const Vec2& p : points) {
    const Vec2 q = p - origin;
    const double r = q.x() * std::cos(alpha) + q.y() * std::sin(alpha) - rho;
    ss += r * r;
  }
  *rho_m = rho;
  *alpha_rad = alpha;
  *rms_m = std::sqrt(ss / n);
}

void VectorizeOptions::Validate() const {
  RequireOption(delta_rho_m > 0.0 && delta_rho_m < 1.0, "vectorize.delta_rho_m", "must be in (0, 1)");
  RequireOption(pixel_m > 0.001 && pixel_m <= 0.5, "vectorize.pixel_m", "must be in (0.001, 0.5]");
  RequireOption(hough_theta_deg >= 0.05 && hough_theta_deg <= 10.0, "vectorize.hough_theta_deg",
                "must be in [0.05, 10] degrees (finer makes OpenCV's accumulator gigabytes)");
  RequireOption(hough_votes >= 2, "vectorize.hough_votes", "must be >= 2");
  RequireOption(hough_min_length_m > 0.0, "vectorize.hough_min_length_m", "must be > 0");
  RequireOption(hough_max_gap_m >= 0.0, "vectorize.hough_max_gap_m", "must be >= 0");
  RequireOption(min_points >= 2, "vectorize.min_points", "must be >= 2");
  RequireOption(min_length_m >= 0.0, "vectorize.min_length_m", "must be >= 0");
  RequireOption(max_point_gap_m > 0.0, "vectorize.max_point_gap_m", "must be > 0");
}

Vectorize::Vectorize(const VectorizeOptions& options) : options_(options) {
  options_.Validate();
}

// Fits eq. 2 to a group, grows it along the profile while the neighbouring returns lie
// within delta_rho of the fit, refits, and keeps the longest contiguous part that fits.
// False if too little is left.
template <typename Next, typename Prev, typename Close>
static bool FitGrowTrimImpl(const VectorizeOptions& opt, const RangeProfile& profile,
                            const std::vector<Vec2>& pts, const std::vector<char>& taken,
                            Next next_valid, Prev prev_valid, Close close, std::vector<int>* run,
                            Line* fit) {
  const Vec2& o = profile.origin_world;
  const int n = profile.size();
  std::vector<char> in_run(n, 0);
  for (int k : *run) in_run[k] = 1;
  auto fits = [&](int k) {
    return DeltaRho(*fit, profile.range_m[k], profile.AngleRad(k)) < opt.delta_rho_m;
  };
  auto refit = [&]() {
    std::vector<Vec2> xy;
    for (int k : *run) xy.push_back(pts[k]);
    double rms;
    FitLinePolar(xy, o, &fit->rho_m, &fit->alpha_rad, &rms);
  };
  for (int iter = 0; iter < 4; ++iter) {
    refit();
    bool grew = false;
    while (static_cast<int>(run->size()) < n) {
      const int kk = next_valid(run->back());
      if (taken[kk] || in_run[kk] || !fits(kk) || !close(run->back(), kk)) break;
      run->push_back(kk);
      in_run[kk] = 1;
      grew = true;
    }
    while (static_cast<int>(run->size()) < n) {
      const int kk = prev_valid(run->front());
      if (taken[kk] || in_run[kk] || !fits(kk) || !close(kk, run->front())) break;
      run->insert(run->begin(), kk);
      in_run[kk] = 1;
      grew = true;
    }
    if (!grew) break;
  }
  refit();
  // Keep the longest contiguous stretch that fits the refined line.
  std::size_t best_begin = 0, best_len = 0;
  for (std::size_t i = 0; i < run->size();) {
    if (!fits((*run)[i])) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < run->size() && fits((*run)[j])) ++j;
    if (j - i > best_len) {
      best_len = j - i;
      best_begin = i;
    }
    i = j;
  }
  if (static_cast<int>(best_len) < opt.min_points) return false;
  *run = std::vector<int>(run->begin() + best_begin, run->begin() + best_begin + best_len);
  refit();
  const Vec2 a = EndpointOnLine(*fit, profile, run->front(), 2 * opt.delta_rho_m);
  const Vec2 b = EndpointOnLine(*fit, profile, run->back(), 2 * opt.delta_rho_m);
  return (b - a).norm() >= opt.min_length_m;
}

Segments Vectorize::Run(const RangeProfile& profile) const {
  Segments out;
  const int n = profile.size();
  std::vector<int> valid;
  for (int k = 0; k < n; ++k)
    if (profile.Valid(k)) valid.push_back(k);
  if (static_cast<int>(valid.size()) < options_.min_points) {
    out.status = StageStatus::kEmptyInput;
    return out;
  }
  std::vector<Vec2> pts(n, Vec2::Zero());
  Eigen::AlignedBox2d box;
  for (int k : valid) {
    pts[k] = profile.PointWorld(k);
    box.extend(pts[k]);
  }

  // 1. Raster the returns (consecutive close returns joined) and run PPHT for seeds.
  const double px = options_.pixel_m;
  const Vec2 lo = box.min() - Vec2::Constant(2 * px);
  const int w = static_cast<int>(std::ceil(box.sizes().x() / px)) + 5;
  const int h = static_cast<int>(std::ceil(box.sizes().y() / px)) + 5;
  cv::Mat img = cv::Mat::zeros(h, w, CV_8UC1);
  auto to_px = [&](const Vec2& p) {
    return cv::Point(static_cast<int>((p.x() - lo.x()) / px), static_cast<int>((p.y() - lo.y()) / px));
  };
  for (std::size_t i = 0; i < valid.size(); ++i) {
    const int k = valid[i];
    const int k2 = valid[(i + 1) % valid.size()];
    if ((pts[k] - pts[k2]).norm() <= options_.max_point_gap_m)
      cv::line(img, to_px(pts[k]), to_px(pts[k2]), 255, 1);
    else
      img.at<std::uint8_t>(to_px(pts[k])) = 255;
  }
  std::vector<cv::Vec4i> seeds_px;
  cv::HoughLinesP(img, seeds_px, 1.0, options_.hough_theta_deg * kPi / 180.0,
                  options_.hough_votes, options_.hough_min_length_m / px,
                  options_.hough_max_gap_m / px);
  struct Seed {
    Vec2 a, b;
    double len;
  };
  std::vector<Seed> seeds;
  for (const auto& s : seeds_px) {
    const Vec2 a = lo + px * Vec2(s[0] + 0.5, s[1] + 0.5);
    const Vec2 b = lo + px * Vec2(s[2] + 0.5, s[3] + 0.5);
    seeds.push_back({a, b, (b - a).norm()});
  }
  std::stable_sort(seeds.begin(), seeds.end(),
                   [](const Seed& x, const Seed& y) { return x.len > y.len; });

  // 2. Group the returns around each seed by eq. 1, split where the profile breaks,
  //    fit eq. 2, regroup around the fit, trim at the extreme returns.
  std::vector<char> taken(n, 0);
  const Vec2& o = profile.origin_world;
  auto next_valid = [&](int k) {
    for (int j = 1; j <= n; ++j)
      if (profile.Valid((k + j) % n)) return (k + j) % n;
    return k;
  };
  auto prev_valid = [&](int k) {
    for (int j = 1; j <= n; ++j)
      if (profile.Valid((k - j + n) % n)) return (k - j + n) % n;
    return k;
  };
  // Two successive returns (k, then the next valid kk) can lie on one surface: few
  // directions apart (a wall seen at a grazing angle has widely spaced returns), or
  // close in metres.
  auto close = [&](int k, int kk) {
    return (kk - k + n) % n <= 3 || (pts[k] - pts[kk]).norm() <= options_.max_point_gap_m;
  };
  std::vector<std::vector<int>> runs_out;  // accepted groups, in profile order each
  for (const Seed& seed : seeds) {
    Line seed_line;
    {
      double rms;
      FitLinePolar({seed.a, seed.b}, o, &seed_line.rho_m, &seed_line.alpha_rad, &rms);
    }
    const Vec2 dir = (seed.b - seed.a) / std::max(seed.len, 1e-9);
    const double reach = options_.hough_max_gap_m + options_.max_point_gap_m;
    std::vector<int> members;
    for (int k : valid) {
      if (taken[k]) continue;
      if (DeltaRho(seed_line, profile.range_m[k], profile.AngleRad(k)) >= options_.delta_rho_m)
        continue;
      const double t = (pts[k] - seed.a).dot(dir);
      if (t < -reach || t > seed.len + reach) continue;
      members.push_back(k);
    }
    if (static_cast<int>(members.size()) < options_.min_points) continue;

    // Runs of members that follow each other in the profile (circularly): a member
    // breaks the run when a return not on this line lies between, or when the gap
    // between the two returns is too wide.
    std::vector<char> is_member(n, 0);
    for (int k : members) is_member[k] = 1;
    auto linked = [&](int k) {  // k and the next valid return belong to one run
      const int kk = next_valid(k);
      return is_member[kk] && !taken[kk] && kk != k && close(k, kk);
    };
    // Start at a member that does not continue a run from its predecessor.
    std::vector<char> has_pred(n, 0);
    for (int k : members)
      if (linked(k)) has_pred[next_valid(k)] = 1;
    std::vector<std::vector<int>> runs;
    for (int k : members) {
      if (has_pred[k]) continue;
      std::vector<int> run{k};
      int cur = k;
      while (linked(cur) && static_cast<int>(run.size()) < n) {
        cur = next_valid(cur);
        if (cur == k) break;
        run.push_back(cur);
      }
      runs.push_back(std::move(run));
    }
    if (runs.empty() && !members.empty()) {  // one closed ring (a round room)
      runs.push_back(members);
    }

    for (std::vector<int>& run : runs) {
      // An earlier group of this seed may have grown into this one.
      run.erase(std::remove_if(run.begin(), run.end(), [&](int k) { return taken[k] != 0; }),
                run.end());
      if (static_cast<int>(run.size()) < options_.min_points) continue;
      Line fit;
      if (!FitGrowTrimImpl(options_, profile, pts, taken, next_valid, prev_valid, close, &run,
                           &fit))
        continue;
      for (int k : run) taken[k] = 1;
      runs_out.push_back(run);
    }
  }

  // 3. Merge neighbouring groups that lie on one line (a wall that PPHT cut in two).
  std::sort(runs_out.begin(), runs_out.end(),
            [](const std::vector<int>& a, const std::vector<int>& b) { return a.front() < b.front(); });
  for (bool merged = true; merged && runs_out.size() > 1;) {
    merged = false;
    for (std::size_t i = 0; i < runs_out.size() && runs_out.size() > 1; ++i) {
      const std::size_t j = (i + 1) % runs_out.size();
      if (next_valid(runs_out[i].back()) != runs_out[j].front()) continue;
      if (!close(runs_out[i].back(), runs_out[j].front())) continue;
      std::vector<int> both = runs_out[i];
      both.insert(both.end(), runs_out[j].begin(), runs_out[j].end());
      std::vector<Vec2> xy;
      for (int k : both) xy.push_back(pts[k]);
      Line fit;
      double rms;
      FitLinePolar(xy, o, &fit.rho_m, &fit.alpha_rad, &rms);
      bool fits = true;
      for (int k : both)
        fits = fits && DeltaRho(fit, profile.range_m[k], profile.AngleRad(k)) < options_.delta_rho_m;
      if (!fits) continue;
      runs_out[i] = both;
      runs_out.erase(runs_out.begin() + j);
      if (j < i) --i;
      merged = true;
    }
  }
  for (const std::vector<int>& run : runs_out) {
    std::vector<Vec2> xy;
    for (int k : run) xy.push_back(pts[k]);
    LineSegment ls;
    Line fit;
    FitLinePolar(xy, o, &fit.rho_m, &fit.alpha_rad, &ls.rms_m);
    ls.rho_m = fit.rho_m;
    ls.alpha_rad = fit.alpha_rad;
    ls.first_k = run.front();
    ls.last_k = run.back();
    ls.num_points = static_cast<int>(run.size());
    const double shift = 2.0 * options_.delta_rho_m;
    ls.seg.a = EndpointOnLine(fit, profile, ls.first_k, shift);
    ls.seg.b = EndpointOnLine(fit, profile, ls.last_k, shift);
    out.lines.push_back(ls);
  }
  std::sort(out.lines.begin(), out.lines.end(),
            [](const LineSegment& x, const LineSegment& y) { return x.first_k < y.first_k; });
  return out;
}

}  // namespace roomex

#include "io/report/chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace roomex::io {
namespace {

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}
std::string Label(double v) {
  char b[32];
  if (std::abs(v) >= 1000 || (std::abs(v) < 0.01 && v != 0)) std::snprintf(b, sizeof b, "%.3g", v);
  else std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}
std::string Escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

// Ticks over [lo, hi]: powers of ten (log) or ~5 round steps (linear).
std::vector<double> Ticks(double lo, double hi, bool log) {
  std::vector<double> t;
  if (log) {
    for (double p = std::pow(10.0, std::floor(std::log10(lo))); p <= hi * 1.0001; p *= 10)
      for (const double m : {1.0, 2.0, 5.0})
        if (m * p >= lo * 0.9999 && m * p <= hi * 1.0001) t.push_back(m * p);
    return t;
  }
  const double raw = (hi - lo) / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double step = raw / mag < 1.5 ? mag : raw / mag < 3.5 ? 2 * mag : raw / mag < 7.5 ? 5 * mag : 10 * mag;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) t.push_back(v);
  return t;
}

}  // namespace

std::string LineChartSvg(const LineChart& c) {
  constexpr double kW = 640, kH = 400, kLeft = 70, kRight = 170, kTop = 40, kBottom = 50;
  const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
                           "#e377c2", "#7f7f7f"};
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  auto usable = [&](double x, double y) {
    return std::isfinite(x) && std::isfinite(y) && (!c.log_x || x > 0) && (!c.log_y || y > 0);
  };
  for (const ChartSeries& s : c.series)
    for (const auto& [x, y] : s.points)
      if (usable(x, y)) {
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
  if (!(x0 <= x1)) x0 = 1, x1 = 10, y0 = 1, y1 = 10;
  if (!c.log_y) y0 = std::min(y0, 0.0);
  if (x1 - x0 < 1e-12) x0 -= c.log_x ? x0 / 2 : 1, x1 += c.log_x ? x1 : 1;
  if (y1 - y0 < 1e-12) y0 -= c.log_y ? y0 / 2 : 1, y1 += c.log_y ? y1 : 1;
  if (!c.log_y) y1 += 0.05 * (y1 - y0);
  auto fx = [&](double x) {
    const double t = c.log_x ? (std::log(x) - std::log(x0)) / (std::log(x1) - std::log(x0))
                             : (x - x0) / (x1 - x0);
    return kLeft + t * (kW - kLeft - kRight);
  };
  auto fy = [&](double y) {
    const double t = c.log_y ? (std::log(y) - std::log(y0)) / (std::log(y1) - std::log(y0))
                             : (y - y0) / (y1 - y0);
    return kH - kBottom - t * (kH - kTop - kBottom);
  };
  std::string o = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + Num(kW) + "\" height=\"" +
                  Num(kH) + "\" font-family=\"sans-serif\" font-size=\"12\">\n"
                  "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  o += "<text x=\"" + Num(kLeft) + "\" y=\"22\" font-size=\"14\">" + Escape(c.title) + "</text>\n";
  for (const double t : Ticks(x0, x1, c.log_x)) {
    o += "<line x1=\"" + Num(fx(t)) + "\" y1=\"" + Num(kTop) + "\" x2=\"" + Num(fx(t)) + "\" y2=\"" +
         Num(kH - kBottom) + "\" stroke=\"#eee\"/>\n";
    o += "<text x=\"" + Num(fx(t)) + "\" y=\"" + Num(kH - kBottom + 16) +
         "\" text-anchor=\"middle\">" + Label(t) + "</text>\n";
  }
  for (const double t : Ticks(y0, y1, c.log_y)) {
    o += "<line x1=\"" + Num(kLeft) + "\" y1=\"" + Num(fy(t)) + "\" x2=\"" + Num(kW - kRight) +
         "\" y2=\"" + Num(fy(t)) + "\" stroke=\"#eee\"/>\n";
    o += "<text x=\"" + Num(kLeft - 6) + "\" y=\"" + Num(fy(t) + 4) + "\" text-anchor=\"end\">" +
         Label(t) + "</text>\n";
  }
  o += "<rect x=\"" + Num(kLeft) + "\" y=\"" + Num(kTop) + "\" width=\"" + Num(kW - kLeft - kRight) +
       "\" height=\"" + Num(kH - kTop - kBottom) + "\" fill=\"none\" stroke=\"#444\"/>\n";
  o += "<text x=\"" + Num((kLeft + kW - kRight) / 2) + "\" y=\"" + Num(kH - 12) +
       "\" text-anchor=\"middle\">" + Escape(c.x_label) + "</text>\n";
  o += "<text transform=\"translate(16," + Num((kTop + kH - kBottom) / 2) +
       ") rotate(-90)\" text-anchor=\"middle\">" + Escape(c.y_label) + "</text>\n";
  for (std::size_t i = 0; i < c.series.size(); ++i) {
    const ChartSeries& s = c.series[i];
    const std::string color = kColors[(s.color >= 0 ? s.color : static_cast<int>(i)) % 8];
    std::string pts;
    for (const auto& [x, y] : s.points)
      if (usable(x, y)) pts += Num(fx(x)) + "," + Num(fy(y)) + " ";
    o += "<polyline fill=\"none\" stroke=\"" + color + "\" stroke-width=\"2\"" +
         (s.dashed ? " stroke-dasharray=\"6,4\"" : "") + " points=\"" + pts + "\"/>\n";
    for (const auto& [x, y] : s.points)
      if (usable(x, y))
        o += "<circle cx=\"" + Num(fx(x)) + "\" cy=\"" + Num(fy(y)) + "\" r=\"3\" fill=\"" + color +
             "\"/>\n";
    const double ly = kTop + 10 + 18 * i;
    o += "<line x1=\"" + Num(kW - kRight + 12) + "\" y1=\"" + Num(ly) + "\" x2=\"" +
         Num(kW - kRight + 32) + "\" y2=\"" + Num(ly) + "\" stroke=\"" + color +
         "\" stroke-width=\"2\"" + (s.dashed ? " stroke-dasharray=\"6,4\"" : "") + "/>\n";
    o += "<text x=\"" + Num(kW - kRight + 38) + "\" y=\"" + Num(ly + 4) + "\">" + Escape(s.name) +
         "</text>\n";
  }
  return o + "</svg>\n";
}

}  // namespace roomex::io

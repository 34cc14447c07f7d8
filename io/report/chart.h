// Line charts as SVG for the benchmarks: one or more series of (x, y) points, linear or
// logarithmic axes, a legend. Computes the text only; the caller writes it.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace roomex::io {

struct ChartSeries {
  std::string name;
  std::vector<std::pair<double, double>> points;  // (x, y), drawn in order
  bool dashed = false;
  int color = -1;  // index into the palette; -1: the series' own index
};

struct LineChart {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;  // log axes skip points <= 0
  std::vector<ChartSeries> series;
};

std::string LineChartSvg(const LineChart& chart);

}  // namespace roomex::io

#include "io/report/chart.h"

#include <gtest/gtest.h>

#include <string>

namespace roomex::io {
namespace {

int Count(const std::string& s, const std::string& what) {
  int n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

TEST(LineChartTest, DrawsEverySeriesWithItsLegendAndEscapesText) {
  LineChart c{"time <per> scan", "rooms", "ms", true, true, {}};
  c.series.push_back({"rooms & co", {{4, 50}, {16, 60}, {64, 70}}});
  c.series.push_back({"2d", {{4, 30}, {16, 40}}, /*dashed=*/true});
  const std::string svg = LineChartSvg(c);
  EXPECT_EQ(Count(svg, "<polyline"), 2);
  EXPECT_EQ(Count(svg, "<circle"), 5);
  EXPECT_NE(svg.find("rooms &amp; co"), std::string::npos);
  EXPECT_NE(svg.find("time &lt;per&gt; scan"), std::string::npos);
  EXPECT_EQ(Count(svg, "stroke-dasharray"), 2);  // the dashed line and its legend
}

// A log axis cannot place 0 or a negative value: those points are left out, not drawn
// at infinity; an empty chart is still a valid picture.
TEST(LineChartTest, LogAxesLeaveOutPointsTheyCannotPlace) {
  LineChart c{"t", "x", "y", true, true, {}};
  c.series.push_back({"s", {{0, 5}, {4, -1}, {4, 10}, {16, 20}}});
  const std::string svg = LineChartSvg(c);
  EXPECT_EQ(Count(svg, "<circle"), 2);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
  const std::string empty = LineChartSvg(LineChart{"none", "x", "y", false, false, {}});
  EXPECT_NE(empty.find("</svg>"), std::string::npos);
}

}  // namespace
}  // namespace roomex::io

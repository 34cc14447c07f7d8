#include "io/report/svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <sstream>
#include <unordered_set>

#include "io/report/run_folder.h"

namespace roomex::io {
namespace {
class Canvas {
 public:
  Canvas(const Eigen::AlignedBox2d& box, double px_per_m) : box_(box), s_(px_per_m) {}
  double X(double x) const { return (x - box_.min().x()) * s_; }
  double Y(double y) const { return (box_.max().y() - y) * s_; }
  double W() const { return box_.sizes().x() * s_; }
  double H() const { return box_.sizes().y() * s_; }
  std::string Pt(const Vec2& p) const {
    std::ostringstream os;
    os << std::fixed << std::setprecision(1) << X(p.x()) << "," << Y(p.y());
    return os.str();
  }
  std::string Path(const Ring2& r) const {
    std::string d;
    for (std::size_t i = 0; i < r.size(); ++i) d += (i ? "L" : "M") + Pt(r[i]);
    return d + "Z";
  }
  double s() const { return s_; }

 private:
  Eigen::AlignedBox2d box_;
  double s_;
};

// A canvas over `box` (a point at the origin if empty) grown by `low` and `high`, at
// most 40 px per metre and 1400 px on its longer side.
Canvas Fit(Eigen::AlignedBox2d box, const Vec2& low, const Vec2& high) {
  if (box.isEmpty()) box.extend(Vec2(0, 0));
  box.extend(box.min() - low);
  box.extend(box.max() + high);
  return Canvas(box, std::min(40.0, 1400.0 / std::max(box.sizes().x(), box.sizes().y())));
}

// The SVG's opening tag and a white background; one decimal from here on.
void Begin(const Canvas& c, std::ostringstream* os) {
  *os << std::fixed << std::setprecision(1);
  *os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << c.W() << "\" height=\"" << c.H()
      << "\" viewBox=\"0 0 " << c.W() << " " << c.H() << "\">\n";
  *os << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
}
}  // namespace

void WriteExplorationSvg(const std::string& path, const ExplorationFigure& f) {
  Eigen::AlignedBox2d box;
  for (const auto& b : f.context_boxes) box.extend(b);
  for (const auto& r : f.explored)
    for (const auto& v : r.outer) box.extend(v);
  for (const auto& p : f.robot_path) box.extend(p);
  for (const auto& c : f.candidates) box.extend(c.position_world);
  const Canvas c = Fit(box, Vec2(1, 1), Vec2(1, 1.8));
  const double scale = c.s();
  std::ostringstream os;
  Begin(c, &os);
  if (!f.context_boxes.empty()) {
    os << "<g fill=\"#b8b8b8\">\n";
    for (const auto& b : f.context_boxes)
      os << "<rect x=\"" << c.X(b.min().x()) << "\" y=\"" << c.Y(b.max().y()) << "\" width=\""
         << b.sizes().x() * scale << "\" height=\"" << b.sizes().y() * scale << "\"/>\n";
    os << "</g>\n";
  }
  // EP comes in pieces cut along tile lines: one path, nonzero fill (holes run clockwise),
  // so that the seams between pieces do not show.
  {
    std::string d;
    for (const auto& r : f.explored) {
      d += c.Path(r.outer);
      for (const auto& h : r.holes) d += c.Path(h);
    }
    os << "<path d=\"" << d << "\" fill=\"#3b6fd8\" fill-opacity=\"0.35\" fill-rule=\"nonzero\" "
       << "stroke=\"none\"/>\n";
  }
  // Rooms like the paper's Fig. 4: a colour each (golden-angle hues), id at the centroid.
  for (std::size_t i = 0; i < f.rooms.size(); ++i) {
    const Room& r = f.rooms[i];
    if (r.merged_into >= 0) continue;  // drawn as part of the room it was merged into
    const int hue = static_cast<int>(std::fmod(r.id * 137.508, 360.0));
    // Rooms of the grid detector have a dashed outline (Algorithm 1's a solid one).
    const bool from_grid = r.source != Room::Source::kWallLoop;
    os << "<path d=\"" << c.Path(r.polygon) << "\" fill=\"hsl(" << hue
       << ",70%,60%)\" fill-opacity=\"0.55\" stroke=\"hsl(" << hue << ",70%,35%)\" stroke-width=\"2\""
       << (from_grid ? " stroke-dasharray=\"8 4\"" : "") << "/>\n";
    Vec2 centroid = Vec2::Zero();
    for (const Vec2& v : r.polygon) centroid += v;
    centroid /= std::max<std::size_t>(1, r.polygon.size());
    os << "<text x=\"" << c.X(centroid.x()) << "\" y=\"" << c.Y(centroid.y())
       << "\" font-size=\"16\" text-anchor=\"middle\" font-family=\"sans-serif\">room " << r.id;
    std::string pieces;  // the rooms merged into it at the end
    for (const Room& m : f.rooms)
      if (m.merged_into == r.id) pieces += (pieces.empty() ? " + " : ", ") + std::to_string(m.id);
    os << pieces << (from_grid ? " (grid)" : "") << "</text>\n";
  }
  os << "<g stroke-width=\"1.5\" stroke-linecap=\"round\">\n";
  for (const auto& [s, kind] : f.boundary)
    if (kind == EdgeKind::kReal)
      os << "<line x1=\"" << c.X(s.a.x()) << "\" y1=\"" << c.Y(s.a.y()) << "\" x2=\"" << c.X(s.b.x())
         << "\" y2=\"" << c.Y(s.b.y()) << "\" stroke=\"#1c2f5e\"/>\n";
  // Closed jump edges (nothing unknown behind them, or nothing its spot would see) are
  // drawn thin and dashed.
  std::vector<char> closed(f.jump_edges.size(), 0);
  for (const Candidate& cd : f.candidates)
    if ((cd.status == Candidate::Status::kClosed || cd.status == Candidate::Status::kNoGain) &&
        cd.jump_edge >= 0 &&
        cd.jump_edge < static_cast<int>(closed.size()))
      closed[cd.jump_edge] = 1;
  for (std::size_t i = 0; i < f.jump_edges.size(); ++i) {
    const JumpEdge& e = f.jump_edges[i];
    os << "<line x1=\"" << c.X(e.seg.a.x()) << "\" y1=\"" << c.Y(e.seg.a.y()) << "\" x2=\""
       << c.X(e.seg.b.x()) << "\" y2=\"" << c.Y(e.seg.b.y()) << "\" stroke=\"#e01010\" "
       << (closed[i] ? "stroke-width=\"1.5\" stroke-dasharray=\"4 3\"" : "stroke-width=\"3\"")
       << "/>\n";
  }
  os << "</g>\n";
  if (f.robot_path.size() >= 2) {
    os << "<polyline fill=\"none\" stroke=\"#2a9d3a\" stroke-width=\"2\" points=\"";
    for (const auto& p : f.robot_path) os << c.Pt(p) << " ";
    os << "\"/>\n";
  }
  for (std::size_t i = 0; i < f.scan_positions.size(); ++i) {
    const Vec2& p = f.scan_positions[i];
    os << "<circle cx=\"" << c.X(p.x()) << "\" cy=\"" << c.Y(p.y())
       << "\" r=\"4\" fill=\"#2a9d3a\"/><text x=\"" << c.X(p.x()) + 5 << "\" y=\""
       << c.Y(p.y()) - 5 << "\" font-size=\"12\" font-family=\"sans-serif\">" << i + 1
       << "</text>\n";
  }
  for (std::size_t i = 0; i < f.candidates.size(); ++i) {
    const Candidate& cd = f.candidates[i];
    const bool ok = cd.status == Candidate::Status::kOk;
    os << "<text x=\"" << c.X(cd.position_world.x()) << "\" y=\"" << c.Y(cd.position_world.y()) + 6
       << "\" font-size=\"18\" text-anchor=\"middle\" font-family=\"sans-serif\" fill=\""
       << (ok ? "#000" : "#999") << "\">*</text>\n";
  }
  if (f.chosen >= 0 && f.chosen < static_cast<int>(f.candidates.size())) {
    const Vec2& g = f.candidates[f.chosen].position_world;
    os << "<circle cx=\"" << c.X(g.x()) << "\" cy=\"" << c.Y(g.y())
       << "\" r=\"9\" fill=\"none\" stroke=\"#e01010\" stroke-width=\"3\"/>\n";
  }
  os << "<text x=\"10\" y=\"24\" font-size=\"18\" font-family=\"sans-serif\">" << f.title
     << "</text>\n";
  os << "<text x=\"10\" y=\"46\" font-size=\"13\" font-family=\"sans-serif\" fill=\"#444\">"
        "blue: exploration polygon, red: jump edges (dashed: closed), *: candidates (grey: "
        "spent), red circle: goal, green: path and scans</text>\n";
  os << "</svg>\n";
  WriteFileAtomic(path, os.str());
}

void WriteRoomShareSvg(const std::string& path, const std::string& title,
                       const std::vector<ShadedRoom>& rooms) {
  Eigen::AlignedBox2d box;
  for (const ShadedRoom& r : rooms)
    for (const Vec2& v : r.polygon) box.extend(v);
  const Canvas c = Fit(box, Vec2(0.5, 0.5), Vec2(0.5, 1.5));
  const double scale = c.s();
  std::ostringstream os;
  Begin(c, &os);
  for (const ShadedRoom& r : rooms) {
    std::string fill = "#cccccc";
    if (r.share >= 0.0) {
      // 0.5 or less red, 1 green, linear between.
      const double t = std::clamp((r.share - 0.5) / 0.5, 0.0, 1.0);
      char rgb[8];
      std::snprintf(rgb, sizeof(rgb), "#%02x%02x%02x", static_cast<int>(220 * (1 - t) + 40 * t),
                    static_cast<int>(60 * (1 - t) + 170 * t), 60);
      fill = rgb;
    }
    os << "<path d=\"" << c.Path(r.polygon) << "\" fill=\"" << fill
       << "\" fill-opacity=\"0.75\" stroke=\"#333\" stroke-width=\"1.5\"/>\n";
  }
  const double font = std::clamp(0.35 * scale, 7.0, 14.0);
  for (const ShadedRoom& r : rooms) {
    if (r.share < 0.0 || r.polygon.empty()) continue;
    Vec2 mid = Vec2::Zero();
    for (const Vec2& v : r.polygon) mid += v;
    mid /= static_cast<double>(r.polygon.size());
    os << "<text x=\"" << c.X(mid.x()) << "\" y=\"" << c.Y(mid.y())
       << "\" font-family=\"sans-serif\" font-size=\"" << font
       << "\" text-anchor=\"middle\">" << r.name << " " << std::lround(100.0 * r.share)
       << "%</text>\n";
  }
  os << "<text x=\"8\" y=\"20\" font-family=\"sans-serif\" font-size=\"15\">" << title
     << "</text>\n</svg>\n";
  WriteFileAtomic(path, os.str());
}

void WritePointMapsSvg(const std::string& path, const std::string& title,
                       const std::vector<PointMapPanel>& panels) {
  Eigen::AlignedBox2d box;
  for (const PointMapPanel& p : panels) {
    for (const Vec2& v : p.points_world) box.extend(v);
    for (const Vec2& v : p.scan_positions) box.extend(v);
  }
  if (box.isEmpty()) box.extend(Vec2(0, 0));
  box.extend(box.min() - Vec2(0.5, 0.5));
  box.extend(box.max() + Vec2(0.5, 1.5));
  const int n = std::max<int>(1, static_cast<int>(panels.size()));
  // One scale for all panels: at most 1600 px across them all and 900 px high.
  const double s = std::min({40.0, 1600.0 / (n * box.sizes().x()), 900.0 / box.sizes().y()});
  const double panel_w = box.sizes().x() * s, h = box.sizes().y() * s + 30;
  std::ostringstream os;
  os << std::fixed << std::setprecision(1);
  os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << n * panel_w << "\" height=\"" << h
     << "\" viewBox=\"0 0 " << n * panel_w << " " << h << "\">\n";
  os << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  os << "<text x=\"8\" y=\"20\" font-family=\"sans-serif\" font-size=\"15\">" << title << "</text>\n";
  for (int i = 0; i < static_cast<int>(panels.size()); ++i) {
    const PointMapPanel& p = panels[i];
    const double ox = i * panel_w;
    auto X = [&](double x) { return ox + (x - box.min().x()) * s; };
    auto Y = [&](double y) { return 30 + (box.max().y() - y) * s; };
    os << "<g><rect x=\"" << ox + 1 << "\" y=\"31\" width=\"" << panel_w - 2 << "\" height=\""
       << h - 32 << "\" fill=\"none\" stroke=\"#999\"/>\n";
    os << "<text x=\"" << ox + 8 << "\" y=\"48\" font-family=\"sans-serif\" font-size=\"13\">"
       << p.title << "</text>\n";
    // One dot per pixel: a figure of a building stays small however many points it has.
    os << "<path fill=\"#222\" d=\"";
    std::unordered_set<long long> drawn;
    for (const Vec2& v : p.points_world) {
      const long long px = std::lround(X(v.x())), py = std::lround(Y(v.y()));
      if (!drawn.insert(px * 1000003LL + py).second) continue;
      os << "M" << px << "," << py << "h1v1h-1z";
    }
    os << "\"/>\n";
    if (!p.scan_positions.empty()) {
      os << "<polyline fill=\"none\" stroke=\"#d33\" stroke-width=\"1.5\" points=\"";
      for (const Vec2& v : p.scan_positions) os << X(v.x()) << "," << Y(v.y()) << " ";
      os << "\"/>\n";
    }
    os << "</g>\n";
  }
  os << "</svg>\n";
  WriteFileAtomic(path, os.str());
}

}  // namespace roomex::io

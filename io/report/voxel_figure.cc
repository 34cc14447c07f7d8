#include "io/report/voxel_figure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "io/report/run_folder.h"

namespace roomex::io {
namespace {

enum Kind : std::uint8_t { kNone = 0, kOccupied, kUnseen, kCandidate, kSeen };

const char* Fill(Kind k, int face) {
  // Top, +x and +y faces get three shades of each colour.
  static const char* kColours[5][3] = {{"", "", ""},
                                       {"#e03c3c", "#b42d2d", "#8c2323"},
                                       {"#46c35a", "#37a047", "#2b7d38"},
                                       {"#3c64e6", "#2f4fb8", "#233c8c"},
                                       {"#ffffff", "#dddddd", "#bbbbbb"}};
  return kColours[k][face];
}

}  // namespace

void WriteVoxelFigureSvg(const std::string& path, const VoxelModel& m, const Nbv3dResult* last,
                         const VoxelFigureOptions& o) {
  const Eigen::Vector3i d = m.dims();
  std::vector<Kind> kind(static_cast<std::size_t>(d.x()) * d.y() * d.z(), kNone);
  const int top = std::min(d.z(), std::max(1, m.Layer(o.cut_height_m)));
  int counts[5] = {0, 0, 0, 0, 0};
  for (int z = 0; z < top; ++z)
    for (int y = 0; y < d.y(); ++y)
      for (int x = 0; x < d.x(); ++x) {
        const VoxelState s = m.State(x, y, z);
        if (s == VoxelState::kOccupied) kind[m.Linear({x, y, z})] = kOccupied;
        else if (s == VoxelState::kUnseen && m.InFootprint(x, y)) kind[m.Linear({x, y, z})] = kUnseen;
      }
  if (last) {
    for (const VoxelIndex& v : last->seen_by_best)
      if (m.Inside(v) && v.z() < top) kind[m.Linear(v)] = kSeen;
    for (const Candidate3d& c : last->candidates)
      if (m.Inside(c.voxel) && c.voxel.z() < top) kind[m.Linear(c.voxel)] = kCandidate;
  }
  for (Kind k : kind) ++counts[k];

  // Isometric projection, seen from +x, +y, above: u = (x - y) cos30, v = (x + y) sin30 - z.
  const double s = o.voxel_px, c30 = std::cos(M_PI / 6), s30 = 0.5;
  auto U = [&](double x, double y) { return (x - y) * c30 * s; };
  auto V = [&](double x, double y, double z) { return ((x + y) * s30 - z) * s; };
  const double u_min = U(0, d.y()), u_max = U(d.x(), 0);
  const double v_min = V(0, 0, top), v_max = V(d.x(), d.y(), 0);
  const double pad = 20, legend = 70;
  const double w = std::max(u_max - u_min + 2 * pad, 800.0);
  const double h = v_max - v_min + 2 * pad + legend;
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << std::lround(w) << "\" height=\""
      << std::lround(h) << "\" viewBox=\"0 0 " << w << " " << h << "\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"#f4f4f8\"/>\n"
      << "<g stroke=\"#333\" stroke-width=\"0.3\" stroke-linejoin=\"round\">\n";
  auto P = [&](double x, double y, double z) {
    char buf[48];
    std::snprintf(buf, sizeof(buf), "%.1f,%.1f ", U(x, y) - u_min + pad,
                  V(x, y, z) - v_min + pad + legend);
    return std::string(buf);
  };
  auto drawn = [&](int x, int y, int z) {
    return x >= 0 && y >= 0 && z >= 0 && x < d.x() && y < d.y() && z < top &&
           kind[m.Linear({x, y, z})] != kNone && kind[m.Linear({x, y, z})] != kCandidate;
  };
  // Painter's order: far (small x + y + z) first.
  for (int sum = 0; sum <= d.x() + d.y() + top; ++sum)
    for (int z = 0; z < top; ++z)
      for (int y = 0; y < d.y(); ++y) {
        const int x = sum - y - z;
        if (x < 0 || x >= d.x()) continue;
        const Kind k = kind[m.Linear({x, y, z})];
        if (k == kNone) continue;
        if (k == kCandidate) {
          // A small flat tile on the candidate's floor, so it hides nothing below it.
          const double a = 0.3, b = 0.7;
          svg << "<polygon fill=\"" << Fill(k, 0) << "\" stroke=\"none\" points=\""
              << P(x + a, y + a, z) << P(x + b, y + a, z) << P(x + b, y + b, z)
              << P(x + a, y + b, z) << "\"/>\n";
          continue;
        }
        if (!drawn(x, y, z + 1))
          svg << "<polygon fill=\"" << Fill(k, 0) << "\" points=\"" << P(x, y, z + 1)
              << P(x + 1, y, z + 1) << P(x + 1, y + 1, z + 1) << P(x, y + 1, z + 1) << "\"/>\n";
        if (!drawn(x + 1, y, z))
          svg << "<polygon fill=\"" << Fill(k, 1) << "\" points=\"" << P(x + 1, y, z)
              << P(x + 1, y + 1, z) << P(x + 1, y + 1, z + 1) << P(x + 1, y, z + 1) << "\"/>\n";
        if (!drawn(x, y + 1, z))
          svg << "<polygon fill=\"" << Fill(k, 2) << "\" points=\"" << P(x, y + 1, z)
              << P(x + 1, y + 1, z) << P(x + 1, y + 1, z + 1) << P(x, y + 1, z + 1) << "\"/>\n";
      }
  svg << "</g>\n<g font-family=\"sans-serif\" font-size=\"13\">\n<text x=\"10\" y=\"20\">"
      << o.title << "</text>\n";
  const char* names[5] = {"", "occupied", "unseen (U)", "candidate (PP)", "seen by chosen view"};
  double lx = 10;
  for (int k = 1; k <= 4; ++k) {
    svg << "<rect x=\"" << lx << "\" y=\"34\" width=\"12\" height=\"12\" fill=\""
        << Fill(static_cast<Kind>(k), 0) << "\" stroke=\"#333\"/><text x=\"" << lx + 16
        << "\" y=\"45\">" << names[k] << " " << counts[k] << "</text>\n";
    lx += 190;
  }
  char cut[96];
  std::snprintf(cut, sizeof(cut), "voxels %.2f m, cut at %.1f m", m.voxel_size_m(),
                o.cut_height_m);
  svg << "<text x=\"10\" y=\"62\" fill=\"#555\">" << cut << "</text>\n</g>\n</svg>\n";
  WriteFileAtomic(path, svg.str());
}

}  // namespace roomex::io

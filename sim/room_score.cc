// Room-segmentation scoring (see room_score.h): labelling, rasterisation, matching, and
// the picture.
#include "sim/room_score.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace roomex::sim {
namespace {

constexpr double kGoldenAngleDeg = 137.50776405;

// HSV (hue in degrees, s and v in [0, 1]) to OpenCV's BGR.
cv::Vec3b HsvToBgr(double hue_deg, double s, double v) {
  const double h = std::fmod(std::fmod(hue_deg, 360.0) + 360.0, 360.0) / 60.0;
  const int i = static_cast<int>(h) % 6;
  const double f = h - std::floor(h);
  const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  const double rgb[6][3] = {{v, t, p}, {q, v, p}, {p, v, t}, {p, q, v}, {t, p, v}, {v, p, q}};
  auto u8 = [](double x) { return static_cast<uchar>(std::lround(std::clamp(x, 0.0, 1.0) * 255)); };
  return {u8(rgb[i][2]), u8(rgb[i][1]), u8(rgb[i][0])};
}

cv::Vec3b PastelColour(int label) { return HsvToBgr(label * kGoldenAngleDeg, 0.28, 1.0); }
cv::Vec3b StrongColour(int label) {
  return HsvToBgr(20.0 + label * kGoldenAngleDeg, 0.95, label % 2 ? 0.75 : 0.55);
}

void CheckSize(const char* what, std::size_t n, int width, int height) {
  if (n != static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
    throw std::invalid_argument(std::string(what) + " has " + std::to_string(n) +
                                " pixels, expected " + std::to_string(width) + " x " +
                                std::to_string(height));
  }
}

}  // namespace

GrayImage ReadGrayPng(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw std::runtime_error(path + ": image does not exist or is not a file");
  }
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot read the image: " + e.what());
  }
  if (image.empty()) throw std::runtime_error(path + ": cannot read the image (not a PNG?)");
  if (image.type() != CV_8UC1) throw std::runtime_error(path + ": image is not 8-bit");
  GrayImage out;
  out.width = image.cols;
  out.height = image.rows;
  out.pixels.resize(static_cast<std::size_t>(image.cols) * image.rows);
  for (int r = 0; r < image.rows; ++r) {
    const uchar* row = image.ptr<uchar>(r);
    std::copy(row, row + image.cols,
              out.pixels.begin() + static_cast<std::ptrdiff_t>(r) * image.cols);
  }
  return out;
}

std::vector<std::uint8_t> FreeMask(const GrayImage& image, int free_threshold) {
  std::vector<std::uint8_t> mask(image.pixels.size(), 0);
  for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = image.pixels[i] > free_threshold ? 1 : 0;
  return mask;
}

LabelImage LabelRegions(const std::vector<std::uint8_t>& mask, int width, int height,
                        int min_pixels) {
  CheckSize("mask", mask.size(), width, height);
  LabelImage out;
  out.width = width;
  out.height = height;
  out.labels.assign(mask.size(), 0);
  if (mask.empty()) return out;
  cv::Mat1b m(height, width);
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c)
      m(r, c) = mask[static_cast<std::size_t>(r) * width + c] ? 255 : 0;
  }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(m, labels, stats, centroids, 8, CV_32S);
  // OpenCV's labels are not promised to follow row-major order of first pixels: relabel.
  std::vector<int> relabel(static_cast<std::size_t>(n), -1);
  relabel[0] = 0;
  for (int r = 0; r < height; ++r) {
    const int* row = labels.ptr<int>(r);
    for (int c = 0; c < width; ++c) {
      const int l = row[c];
      int& to = relabel[static_cast<std::size_t>(l)];
      if (to < 0) to = stats.at<int>(l, cv::CC_STAT_AREA) > min_pixels ? ++out.count : 0;
      out.labels[static_cast<std::size_t>(r) * width + c] = to;
    }
  }
  return out;
}

LabelImage GroundTruthRooms(const std::string& gt_png_path, int min_pixels) {
  const GrayImage gt = ReadGrayPng(gt_png_path);
  return LabelRegions(FreeMask(gt, 250), gt.width, gt.height, min_pixels);
}

LabelImage RasterizeRooms(const std::vector<Ring2>& polygons, int width, int height,
                          double resolution_m) {
  if (width < 0 || height < 0) throw std::invalid_argument("RasterizeRooms: negative size");
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m)) {
    throw std::invalid_argument("RasterizeRooms: resolution_m must be > 0");
  }
  LabelImage out;
  out.width = width;
  out.height = height;
  out.count = static_cast<int>(polygons.size());
  out.labels.assign(static_cast<std::size_t>(width) * height, 0);
  std::vector<double> xs;
  for (std::size_t k = 0; k < polygons.size(); ++k) {
    const Ring2& poly = polygons[k];
    if (poly.size() < 3) continue;
    const int label = static_cast<int>(k) + 1;
    double y_min = poly[0].y(), y_max = poly[0].y();
    for (const Vec2& p : poly) {
      y_min = std::min(y_min, p.y());
      y_max = std::max(y_max, p.y());
    }
    if (!std::isfinite(y_min) || !std::isfinite(y_max)) continue;
    // Rows whose centre y = (height - 1 - r + 0.5) * res lies in [y_min, y_max].
    const int r_lo = std::max(0, static_cast<int>(std::floor(height - 0.5 - y_max / resolution_m)));
    const int r_hi =
        std::min(height - 1, static_cast<int>(std::ceil(height - 0.5 - y_min / resolution_m)));
    for (int r = r_lo; r <= r_hi; ++r) {
      const double y = (height - 1 - r + 0.5) * resolution_m;
      xs.clear();
      for (std::size_t i = 0; i < poly.size(); ++i) {
        const Vec2& a = poly[i];
        const Vec2& b = poly[(i + 1) % poly.size()];
        if ((a.y() <= y) == (b.y() <= y)) continue;  // half-open: min <= y < max
        xs.push_back(a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
      }
      std::sort(xs.begin(), xs.end());
      for (std::size_t i = 0; i + 1 < xs.size(); i += 2) {
        // Columns whose centre x = (c + 0.5) * res lies in [xs[i], xs[i + 1]).
        const double c_lo = std::ceil(xs[i] / resolution_m - 0.5);
        const double c_hi = std::ceil(xs[i + 1] / resolution_m - 0.5) - 1.0;
        const int c0 = static_cast<int>(std::max(0.0, c_lo));
        const int c1 = static_cast<int>(std::min(static_cast<double>(width - 1), c_hi));
        int* row = out.labels.data() + static_cast<std::size_t>(r) * width;
        for (int c = c0; c <= c1; ++c) {
          if (row[c] == 0) row[c] = label;
        }
      }
    }
  }
  return out;
}

SegmentationScore Score(const LabelImage& detected, const LabelImage& truth,
                        const std::vector<std::uint8_t>& free_mask) {
  const int w = truth.width, h = truth.height;
  if (detected.width != w || detected.height != h) {
    throw std::invalid_argument("Score: detected image is " + std::to_string(detected.width) +
                                " x " + std::to_string(detected.height) + ", truth is " +
                                std::to_string(w) + " x " + std::to_string(h));
  }
  CheckSize("detected labels", detected.labels.size(), w, h);
  CheckSize("truth labels", truth.labels.size(), w, h);
  CheckSize("free mask", free_mask.size(), w, h);
  const int nd = detected.count, nt = truth.count;
  // overlap[d * (nt + 1) + t]; row / column 0 = no room.
  std::vector<long> overlap(static_cast<std::size_t>(nd + 1) * (nt + 1), 0);
  for (std::size_t i = 0; i < free_mask.size(); ++i) {
    if (!free_mask[i]) continue;
    const int d = detected.labels[i], t = truth.labels[i];
    if (d < 0 || d > nd || t < 0 || t > nt) {
      throw std::invalid_argument("Score: a label is outside 0..count");
    }
    ++overlap[static_cast<std::size_t>(d) * (nt + 1) + t];
  }
  auto at = [&](int d, int t) { return overlap[static_cast<std::size_t>(d) * (nt + 1) + t]; };
  std::vector<long> area_d(static_cast<std::size_t>(nd + 1), 0),
      area_t(static_cast<std::size_t>(nt + 1), 0);
  for (int d = 0; d <= nd; ++d) {
    for (int t = 0; t <= nt; ++t) {
      area_d[static_cast<std::size_t>(d)] += at(d, t);
      area_t[static_cast<std::size_t>(t)] += at(d, t);
    }
  }

  SegmentationScore s;
  auto make = [](int label, long area, int match, long match_area, long ov) {
    RoomMatch m;
    m.label = label;
    m.area_px = static_cast<int>(area);
    m.match = match;
    m.match_area_px = static_cast<int>(match_area);
    m.overlap_px = static_cast<int>(ov);
    m.ratio = area > 0 ? static_cast<double>(ov) / static_cast<double>(area) : 0.0;
    const long uni = area + match_area - ov;
    m.iou = match > 0 && uni > 0 ? static_cast<double>(ov) / static_cast<double>(uni) : 0.0;
    return m;
  };
  long sum_ov_d = 0, sum_area_d = 0;
  for (int d = 1; d <= nd; ++d) {
    if (area_d[static_cast<std::size_t>(d)] == 0) continue;
    int best = 0;
    long best_ov = 0;
    for (int t = 1; t <= nt; ++t) {
      if (at(d, t) > best_ov) {
        best = t;
        best_ov = at(d, t);
      }
    }
    s.detected.push_back(make(d, area_d[static_cast<std::size_t>(d)], best,
                              best > 0 ? area_t[static_cast<std::size_t>(best)] : 0, best_ov));
    sum_ov_d += best_ov;
    sum_area_d += area_d[static_cast<std::size_t>(d)];
  }
  long sum_ov_t = 0, sum_area_t = 0;
  for (int t = 1; t <= nt; ++t) {
    if (area_t[static_cast<std::size_t>(t)] == 0) continue;
    int best = 0;
    long best_ov = 0;
    for (int d = 1; d <= nd; ++d) {
      if (at(d, t) > best_ov) {
        best = d;
        best_ov = at(d, t);
      }
    }
    s.truth.push_back(make(t, area_t[static_cast<std::size_t>(t)], best,
                           best > 0 ? area_d[static_cast<std::size_t>(best)] : 0, best_ov));
    sum_ov_t += best_ov;
    sum_area_t += area_t[static_cast<std::size_t>(t)];
  }
  s.detected_rooms = static_cast<int>(s.detected.size());
  s.gt_rooms = static_cast<int>(s.truth.size());
  if (!s.detected.empty()) {
    double sum = 0.0;
    for (const RoomMatch& m : s.detected) sum += m.ratio;
    s.precision_room_mean = sum / static_cast<double>(s.detected.size());
    s.precision_pixel = static_cast<double>(sum_ov_d) / static_cast<double>(sum_area_d);
  }
  if (!s.truth.empty()) {
    double sum = 0.0, sum_iou = 0.0;
    for (const RoomMatch& m : s.truth) {
      sum += m.ratio;
      sum_iou += m.iou;
    }
    s.recall_room_mean = sum / static_cast<double>(s.truth.size());
    s.recall_pixel = static_cast<double>(sum_ov_t) / static_cast<double>(sum_area_t);
    s.mean_iou = sum_iou / static_cast<double>(s.truth.size());
  }
  return s;
}

void WriteRoomsPicture(const std::string& path, const GrayImage& map, const LabelImage& truth,
                       const LabelImage& detected, const std::vector<Ring2>& polygons,
                       double resolution_m, const std::vector<std::string>& caption) {
  const int w = map.width, h = map.height;
  CheckSize("map", map.pixels.size(), w, h);
  if (truth.width != w || truth.height != h || detected.width != w || detected.height != h) {
    throw std::invalid_argument(path + ": map, truth and detected images differ in size");
  }
  CheckSize("truth labels", truth.labels.size(), w, h);
  CheckSize("detected labels", detected.labels.size(), w, h);
  constexpr int kLineHeight_px = 18, kMargin_px = 6;
  const int header =
      caption.empty() ? 0 : kMargin_px + kLineHeight_px * static_cast<int>(caption.size());
  const int canvas_w = std::max(w, 560);
  cv::Mat3b canvas(h + header, canvas_w, cv::Vec3b(255, 255, 255));
  cv::Mat3b img = canvas(cv::Rect(0, header, w, h));
  constexpr double kFillAlpha = 0.3;
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * w + c;
      cv::Vec3b px(255, 255, 255);
      if (map.pixels[i] <= 250) {
        // Not free: the map's own grey, darkened so that free space stands out.
        const auto g = static_cast<uchar>(map.pixels[i] * 3 / 4);
        px = cv::Vec3b(g, g, g);
      } else {
        if (truth.labels[i] > 0) px = PastelColour(truth.labels[i]);
        else px = cv::Vec3b(90, 90, 90);
        if (detected.labels[i] > 0) {
          const cv::Vec3b d = StrongColour(detected.labels[i]);
          for (int k = 0; k < 3; ++k) {
            px[k] = static_cast<uchar>(std::lround((1 - kFillAlpha) * px[k] + kFillAlpha * d[k]));
          }
        }
      }
      img(r, c) = px;
    }
  }
  // True rooms: each numbered (its label in the bench's JSON) in small grey type at its
  // centre, so that a missed one can be found; the lines that divide them (free on the
  // map, in no true room) drawn dark.
  std::vector<double> sum_c(static_cast<std::size_t>(truth.count) + 1, 0.0),
      sum_r(sum_c.size(), 0.0), n_px(sum_c.size(), 0.0);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const int l = truth.labels[static_cast<std::size_t>(r) * w + c];
      if (l <= 0 || l > truth.count) continue;
      sum_c[static_cast<std::size_t>(l)] += c;
      sum_r[static_cast<std::size_t>(l)] += r;
      n_px[static_cast<std::size_t>(l)] += 1.0;
    }
  }
  for (int l = 1; l <= truth.count; ++l) {
    const auto k = static_cast<std::size_t>(l);
    if (n_px[k] <= 0.0) continue;
    cv::putText(img, "t" + std::to_string(l),
                cv::Point(static_cast<int>(sum_c[k] / n_px[k]) - 8, static_cast<int>(sum_r[k] / n_px[k]) + 16),
                cv::FONT_HERSHEY_PLAIN, 0.8, cv::Scalar(110, 110, 110), 1, cv::LINE_AA);
  }
  // Outlines in sub-pixel coordinates: column = x / res - 0.5, row = h - 0.5 - y / res.
  constexpr int kShift = 4;
  const double scale = static_cast<double>(1 << kShift);
  for (std::size_t k = 0; k < polygons.size(); ++k) {
    const Ring2& poly = polygons[k];
    if (poly.size() < 2) continue;
    std::vector<cv::Point> pts;
    double cx = 0.0, cy = 0.0;
    for (const Vec2& p : poly) {
      const double col = p.x() / resolution_m - 0.5, row = h - 0.5 - p.y() / resolution_m;
      pts.emplace_back(static_cast<int>(std::lround(col * scale)),
                       static_cast<int>(std::lround(row * scale)));
      cx += col;
      cy += row;
    }
    const int label = static_cast<int>(k) + 1;
    const cv::Vec3b col = StrongColour(label);
    const cv::Scalar colour(col[0], col[1], col[2]);
    cv::polylines(img, std::vector<std::vector<cv::Point>>{pts}, true, colour, 2, cv::LINE_AA,
                  kShift);
    cx /= static_cast<double>(poly.size());
    cy /= static_cast<double>(poly.size());
    cv::putText(img, std::to_string(label),
                cv::Point(static_cast<int>(cx) - 6, static_cast<int>(cy) + 5),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv::LINE_AA);
  }
  for (std::size_t i = 0; i < caption.size(); ++i) {
    cv::putText(canvas, caption[i],
                cv::Point(kMargin_px, kMargin_px + kLineHeight_px * static_cast<int>(i + 1) - 5),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  bool ok = false;
  try {
    ok = cv::imwrite(path, canvas);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot write the picture: " + e.what());
  }
  if (!ok) throw std::runtime_error(path + ": cannot write the picture");
}

std::vector<char> RoomsConnectedToStart(const LabelImage& truth,
                                        const std::vector<std::uint8_t>& free_mask,
                                        int start_row, int start_col) {
  const int w = truth.width, h = truth.height;
  CheckSize("truth labels", truth.labels.size(), w, h);
  CheckSize("free mask", free_mask.size(), w, h);
  std::vector<char> reached(static_cast<std::size_t>(std::max(truth.count, 0)) + 1, 0);
  if (start_row < 0 || start_row >= h || start_col < 0 || start_col >= w) return reached;
  auto index = [w](int r, int c) { return static_cast<std::size_t>(r) * w + c; };
  if (!free_mask[index(start_row, start_col)]) return reached;
  std::vector<char> seen(free_mask.size(), 0);
  std::deque<std::pair<int, int>> queue{{start_row, start_col}};
  seen[index(start_row, start_col)] = 1;
  while (!queue.empty()) {  // each pixel enters once: bounded by the image
    const auto [r, c] = queue.front();
    queue.pop_front();
    const int label = truth.labels[index(r, c)];
    if (label > 0 && label <= truth.count) reached[static_cast<std::size_t>(label)] = 1;
    const int nr[4] = {r + 1, r - 1, r, r}, nc[4] = {c, c, c + 1, c - 1};
    for (int k = 0; k < 4; ++k) {
      if (nr[k] < 0 || nr[k] >= h || nc[k] < 0 || nc[k] >= w) continue;
      const std::size_t i = index(nr[k], nc[k]);
      if (!free_mask[i] || seen[i]) continue;
      seen[i] = 1;
      queue.emplace_back(nr[k], nc[k]);
    }
  }
  return reached;
}

RecallOver MeanRecallOver(const SegmentationScore& score, const std::vector<char>& keep) {
  RecallOver out;
  double sum = 0.0;
  for (const RoomMatch& m : score.truth) {
    if (m.label < 0 || static_cast<std::size_t>(m.label) >= keep.size() ||
        !keep[static_cast<std::size_t>(m.label)])
      continue;
    sum += m.ratio;
    ++out.rooms;
  }
  if (out.rooms > 0) out.recall_room_mean = sum / out.rooms;
  return out;
}

}  // namespace roomex::sim

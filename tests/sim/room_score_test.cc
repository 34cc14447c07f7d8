// Known-answer tests for the room-segmentation score (sim/room_score.h): matching,
// precision / recall / IoU as room means and pixel-pooled, ground-truth labelling of a
// PNG with 8-connectivity and the small-region rule, rasterisation in the world frame.
#include "sim/room_score.h"

#include <gtest/gtest.h>

#include "tests/sim/png_encoder.h"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace roomex::sim {
namespace {
using test::EncodePng;

std::string TempPath(const std::string& file) {
  std::string dir = ::testing::TempDir();
  if (!dir.empty() && dir.back() != '/') dir += '/';
  return dir + "roomex_room_score_test_" + file;
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}


// A width x height label image whose column ranges [c0, c1] (all rows) carry labels.
struct Band {
  int c0, c1, label;
};
LabelImage Columns(int width, int height, const std::vector<Band>& bands) {
  LabelImage img;
  img.width = width;
  img.height = height;
  img.labels.assign(static_cast<std::size_t>(width) * height, 0);
  for (const Band& b : bands) {
    img.count = std::max(img.count, b.label);
    for (int r = 0; r < height; ++r) {
      for (int c = b.c0; c <= b.c1; ++c)
        img.labels[static_cast<std::size_t>(r) * width + c] = b.label;
    }
  }
  return img;
}

std::vector<std::uint8_t> AllFree(int width, int height) {
  return std::vector<std::uint8_t>(static_cast<std::size_t>(width) * height, 1);
}

int CountLabel(const LabelImage& img, int label) {
  int n = 0;
  for (int l : img.labels) n += l == label;
  return n;
}

constexpr double kEps = 1e-12;

// Two true rooms of 60 and 200 px and 40 free px in no room; one detection covers the
// first exactly, the other covers half of the second and spills 40 px outside any room.
TEST(RoomScore, OneExactOneHalfKnownAnswers) {
  const int w = 30, h = 10;
  const LabelImage truth = Columns(w, h, {{0, 5, 1}, {6, 25, 2}});
  const LabelImage detected = Columns(w, h, {{0, 5, 1}, {16, 29, 2}});
  const SegmentationScore s = Score(detected, truth, AllFree(w, h));
  EXPECT_EQ(s.detected_rooms, 2);
  EXPECT_EQ(s.gt_rooms, 2);
  // Precision: 60/60 and 100/140.
  EXPECT_NEAR(s.precision_room_mean, (1.0 + 100.0 / 140.0) / 2.0, kEps);
  EXPECT_NEAR(s.precision_pixel, 160.0 / 200.0, kEps);
  // Recall: 60/60 and 100/200.
  EXPECT_NEAR(s.recall_room_mean, 0.75, kEps);
  EXPECT_NEAR(s.recall_pixel, 160.0 / 260.0, kEps);
  // IoU: 1 and 100 / (200 + 140 - 100).
  EXPECT_NEAR(s.mean_iou, (1.0 + 100.0 / 240.0) / 2.0, kEps);
  ASSERT_EQ(s.detected.size(), 2u);
  EXPECT_EQ(s.detected[1].label, 2);
  EXPECT_EQ(s.detected[1].match, 2);
  EXPECT_EQ(s.detected[1].area_px, 140);
  EXPECT_EQ(s.detected[1].overlap_px, 100);
  ASSERT_EQ(s.truth.size(), 2u);
  EXPECT_EQ(s.truth[1].match, 2);
  EXPECT_EQ(s.truth[1].area_px, 200);
  EXPECT_EQ(s.truth[1].match_area_px, 140);
}

TEST(RoomScore, OverSegmentationHasFullPrecisionHalfRecall) {
  const int w = 20, h = 10;
  const LabelImage truth = Columns(w, h, {{0, 19, 1}});
  const LabelImage detected = Columns(w, h, {{0, 9, 1}, {10, 19, 2}});
  const SegmentationScore s = Score(detected, truth, AllFree(w, h));
  EXPECT_EQ(s.detected_rooms, 2);
  EXPECT_EQ(s.gt_rooms, 1);
  EXPECT_NEAR(s.precision_room_mean, 1.0, kEps);
  EXPECT_NEAR(s.precision_pixel, 1.0, kEps);
  EXPECT_NEAR(s.recall_room_mean, 0.5, kEps);
  EXPECT_NEAR(s.recall_pixel, 0.5, kEps);
  EXPECT_NEAR(s.mean_iou, 0.5, kEps);
  EXPECT_EQ(s.truth[0].match, 1);  // a tie goes to the lower label
}

TEST(RoomScore, UnderSegmentationHasHalfPrecisionFullRecall) {
  const int w = 20, h = 10;
  const LabelImage truth = Columns(w, h, {{0, 9, 1}, {10, 19, 2}});
  const LabelImage detected = Columns(w, h, {{0, 19, 1}});
  const SegmentationScore s = Score(detected, truth, AllFree(w, h));
  EXPECT_NEAR(s.precision_room_mean, 0.5, kEps);
  EXPECT_NEAR(s.precision_pixel, 0.5, kEps);
  EXPECT_NEAR(s.recall_room_mean, 1.0, kEps);
  EXPECT_NEAR(s.recall_pixel, 1.0, kEps);
  EXPECT_NEAR(s.mean_iou, 0.5, kEps);
  EXPECT_EQ(s.detected[0].match, 1);
}

TEST(RoomScore, UnmatchedRoomsScoreZero) {
  const int w = 30, h = 10;
  // True room 2 is touched by nothing; detected room 2 lies outside every true room.
  const LabelImage truth = Columns(w, h, {{0, 9, 1}, {10, 19, 2}});
  const LabelImage detected = Columns(w, h, {{0, 9, 1}, {20, 29, 2}});
  const SegmentationScore s = Score(detected, truth, AllFree(w, h));
  EXPECT_NEAR(s.precision_room_mean, 0.5, kEps);
  EXPECT_NEAR(s.precision_pixel, 0.5, kEps);
  EXPECT_NEAR(s.recall_room_mean, 0.5, kEps);
  EXPECT_NEAR(s.recall_pixel, 0.5, kEps);
  EXPECT_NEAR(s.mean_iou, 0.5, kEps);
  EXPECT_EQ(s.detected[1].match, 0);
  EXPECT_EQ(s.truth[1].match, 0);
  EXPECT_EQ(s.truth[1].iou, 0.0);
}

// Three true rooms side by side; a wall column (not free) cuts the third off from the
// start, and a one-pixel gap in the first wall joins the second. Only the first two can
// be entered; the mean recall over them leaves the unreachable third out.
TEST(RoomScore, RoomsBehindAClosedWallAreNotReachableAndLeaveTheReachableRecall) {
  const int w = 30, h = 10;
  const LabelImage truth = Columns(w, h, {{0, 8, 1}, {10, 18, 2}, {20, 29, 3}});
  std::vector<std::uint8_t> free_mask = AllFree(w, h);
  for (int r = 0; r < h; ++r) {
    free_mask[static_cast<std::size_t>(r) * w + 9] = r == 4 ? 1 : 0;  // a gap of one pixel
    free_mask[static_cast<std::size_t>(r) * w + 19] = 0;              // closed
  }
  const std::vector<char> reach = RoomsConnectedToStart(truth, free_mask, 5, 2);
  ASSERT_EQ(reach.size(), 4u);
  EXPECT_TRUE(reach[1]);
  EXPECT_TRUE(reach[2]);
  EXPECT_FALSE(reach[3]);
  // Detected: room 1 exactly, half of room 2, nothing of room 3.
  const LabelImage detected = Columns(w, h, {{0, 8, 1}, {10, 13, 2}});
  const SegmentationScore s = Score(detected, truth, free_mask);
  const RecallOver r = MeanRecallOver(s, reach);
  EXPECT_EQ(r.rooms, 2);
  EXPECT_NEAR(r.recall_room_mean, (1.0 + 40.0 / 90.0) / 2.0, kEps);
  EXPECT_NEAR(s.recall_room_mean, (1.0 + 40.0 / 90.0 + 0.0) / 3.0, kEps);
  // A start on a wall, or off the image, reaches nothing.
  for (const char f : RoomsConnectedToStart(truth, free_mask, 0, 19)) EXPECT_FALSE(f);
  for (const char f : RoomsConnectedToStart(truth, free_mask, -1, 2)) EXPECT_FALSE(f);
  EXPECT_EQ(MeanRecallOver(s, {}).rooms, 0);
}

TEST(RoomScore, NothingDetected) {
  const int w = 20, h = 10;
  const LabelImage truth = Columns(w, h, {{0, 9, 1}});
  const LabelImage detected = Columns(w, h, {});
  const SegmentationScore s = Score(detected, truth, AllFree(w, h));
  EXPECT_EQ(s.detected_rooms, 0);
  EXPECT_EQ(s.gt_rooms, 1);
  EXPECT_EQ(s.precision_room_mean, 0.0);
  EXPECT_EQ(s.precision_pixel, 0.0);
  EXPECT_EQ(s.recall_room_mean, 0.0);
  EXPECT_EQ(s.recall_pixel, 0.0);
  EXPECT_EQ(s.mean_iou, 0.0);
}

TEST(RoomScore, CountsOnlyFreePixels) {
  const int w = 20, h = 10;
  // The detection covers true room 1 (cols 0..9) and the wall column 10; a detected room
  // entirely on occupied pixels (cols 15..19) does not count at all.
  const LabelImage truth = Columns(w, h, {{0, 9, 1}, {11, 19, 2}});
  const LabelImage detected = Columns(w, h, {{0, 10, 1}, {15, 19, 2}});
  std::vector<std::uint8_t> free_mask = AllFree(w, h);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      if (c == 10 || c >= 15) free_mask[static_cast<std::size_t>(r) * w + c] = 0;
    }
  }
  const SegmentationScore s = Score(detected, truth, free_mask);
  EXPECT_EQ(s.detected_rooms, 1);
  EXPECT_EQ(s.gt_rooms, 2);  // room 2 keeps cols 11..14
  EXPECT_NEAR(s.precision_room_mean, 1.0, kEps);
  EXPECT_NEAR(s.precision_pixel, 1.0, kEps);
  EXPECT_NEAR(s.recall_room_mean, 0.5, kEps);
  EXPECT_NEAR(s.recall_pixel, 100.0 / 140.0, kEps);
  EXPECT_EQ(s.truth[1].area_px, 40);
}

TEST(RoomScore, SizeMismatchThrows) {
  const LabelImage a = Columns(10, 10, {{0, 4, 1}});
  const LabelImage b = Columns(11, 10, {{0, 4, 1}});
  EXPECT_THROW(Score(a, b, AllFree(11, 10)), std::invalid_argument);
  EXPECT_THROW(Score(a, a, AllFree(11, 10)), std::invalid_argument);
}

TEST(LabelRegions, DropsRegionsOfAtMostMinPixels) {
  // Three regions separated by zero columns: 100 px (dropped), 110 px, 90 px (dropped).
  const int w = 33, h = 10;
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(w) * h, 0);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      if (c <= 9 || (c >= 11 && c <= 21) || (c >= 23 && c <= 31)) {
        mask[static_cast<std::size_t>(r) * w + c] = 1;
      }
    }
  }
  const LabelImage img = LabelRegions(mask, w, h, 100);
  EXPECT_EQ(img.count, 1);
  EXPECT_EQ(img.At(0, 0), 0);
  EXPECT_EQ(img.At(5, 15), 1);
  EXPECT_EQ(img.At(5, 25), 0);
  EXPECT_EQ(CountLabel(img, 1), 110);
  const LabelImage all = LabelRegions(mask, w, h, 0);
  EXPECT_EQ(all.count, 3);
  EXPECT_EQ(all.At(0, 0), 1);  // numbered in row-major order of their first pixel
  EXPECT_EQ(all.At(0, 11), 2);
  EXPECT_EQ(all.At(0, 23), 3);
}

// A 60 x 30 ground truth: a black frame, a vertical wall at column 30, and in the right
// half a closet (rows 1..8, cols 50..58: 72 px) closed by black lines, which is dropped.
// One pixel of value 250 (not free) and one of 251 (free) in the left room.
TEST(GroundTruthRooms, ReadsRegionsFromPng) {
  const int w = 60, h = 30;
  std::vector<std::uint8_t> px(static_cast<std::size_t>(w) * h, 255);
  auto set = [&](int r, int c, std::uint8_t v) { px[static_cast<std::size_t>(r) * w + c] = v; };
  for (int c = 0; c < w; ++c) set(0, c, 0), set(h - 1, c, 0);
  for (int r = 0; r < h; ++r) set(r, 0, 0), set(r, w - 1, 0), set(r, 30, 0);
  for (int c = 49; c < w; ++c) set(9, c, 0);
  for (int r = 0; r <= 9; ++r) set(r, 49, 0);
  set(5, 5, 250);
  set(6, 6, 251);
  const std::string path = TempPath("gt.png");
  WriteFile(path, EncodePng(w, h, px));
  const LabelImage gt = GroundTruthRooms(path);
  EXPECT_EQ(gt.width, w);
  EXPECT_EQ(gt.height, h);
  ASSERT_EQ(gt.count, 2);
  EXPECT_EQ(gt.At(1, 1), 1);
  EXPECT_EQ(gt.At(1, 31), 2);
  EXPECT_EQ(gt.At(5, 5), 0);
  EXPECT_EQ(gt.At(6, 6), 1);
  EXPECT_EQ(gt.At(4, 54), 0);  // the closet
  EXPECT_EQ(CountLabel(gt, 1), 28 * 29 - 1);
  EXPECT_EQ(CountLabel(gt, 2), 28 * 28 - 90);
  // With no size limit the closet is a room of its own.
  EXPECT_EQ(GroundTruthRooms(path, 0).count, 3);
}

// Regions are 8-connected: free pixels touch across a 1-px diagonal line (one region),
// but not across a staircase line whose pixels are 4-connected (two regions).
TEST(GroundTruthRooms, DiagonalBordersUnderEightConnectivity) {
  const int n = 20;
  std::vector<std::uint8_t> diagonal(static_cast<std::size_t>(n) * n, 255);
  std::vector<std::uint8_t> staircase = diagonal;
  for (int r = 0; r < n; ++r) {
    diagonal[static_cast<std::size_t>(r) * n + r] = 0;
    staircase[static_cast<std::size_t>(r) * n + r] = 0;
    if (r + 1 < n) staircase[static_cast<std::size_t>(r) * n + r + 1] = 0;
  }
  const std::string p1 = TempPath("diagonal.png"), p2 = TempPath("staircase.png");
  WriteFile(p1, EncodePng(n, n, diagonal));
  WriteFile(p2, EncodePng(n, n, staircase));
  const LabelImage one = GroundTruthRooms(p1);
  EXPECT_EQ(one.count, 1);
  EXPECT_EQ(CountLabel(one, 1), n * n - n);
  const LabelImage two = GroundTruthRooms(p2);
  ASSERT_EQ(two.count, 2);
  EXPECT_EQ(CountLabel(two, 1), 171);  // above the line, first in row-major order
  EXPECT_EQ(CountLabel(two, 2), 190);
  EXPECT_EQ(two.At(0, 19), 1);
  EXPECT_EQ(two.At(19, 0), 2);
}

TEST(GroundTruthRooms, MissingFileNamesIt) {
  try {
    GroundTruthRooms("/nonexistent/x_gt_segmentation.png");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x_gt_segmentation.png"), std::string::npos);
  }
}

// World x = (c + 0.5) * res, y = (rows - 1 - r + 0.5) * res: row 0 is the top.
TEST(RasterizeRooms, RectangleInWorldFrameWithYFlip) {
  const int w = 20, h = 10;
  const double res = 0.05;
  // x in [0.1, 0.3] -> columns 2..5; y in [0.1, 0.2] -> image rows 6..7 (near the bottom).
  const Ring2 rect = {Vec2(0.1, 0.1), Vec2(0.3, 0.1), Vec2(0.3, 0.2), Vec2(0.1, 0.2)};
  const LabelImage img = RasterizeRooms({rect}, w, h, res);
  EXPECT_EQ(img.count, 1);
  EXPECT_EQ(CountLabel(img, 1), 8);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const bool inside = r >= 6 && r <= 7 && c >= 2 && c <= 5;
      EXPECT_EQ(img.At(r, c), inside ? 1 : 0) << r << "," << c;
    }
  }
  // Clockwise gives the same pixels.
  const Ring2 cw(rect.rbegin(), rect.rend());
  EXPECT_EQ(RasterizeRooms({cw}, w, h, res).labels, img.labels);
}

TEST(RasterizeRooms, LShapeOverlapClippingAndDegenerate) {
  const int w = 10, h = 10;
  const double res = 1.0;
  // An L: [0,4]x[0,2] plus [0,2]x[2,4] -> 8 + 4 = 12 pixels in the bottom-left corner.
  const Ring2 l_shape = {Vec2(0, 0), Vec2(4, 0), Vec2(4, 2), Vec2(2, 2), Vec2(2, 4), Vec2(0, 4)};
  // A square overlapping the L and hanging off the image on the right: [3,12]x[1,3].
  const Ring2 square = {Vec2(3, 1), Vec2(12, 1), Vec2(12, 3), Vec2(3, 3)};
  const Ring2 segment = {Vec2(0, 0), Vec2(5, 5)};
  const LabelImage img = RasterizeRooms({l_shape, square, segment}, w, h, res);
  EXPECT_EQ(img.count, 3);
  EXPECT_EQ(CountLabel(img, 1), 12);
  EXPECT_EQ(CountLabel(img, 2), 7 * 2 - 1);  // cols 3..9, rows y 1..2, minus the L's pixel
  EXPECT_EQ(CountLabel(img, 3), 0);
  EXPECT_EQ(img.At(9, 0), 1);  // bottom-left pixel
  EXPECT_EQ(img.At(6, 1), 1);  // y centre 3.5, x centre 1.5: in the L's upper arm
  EXPECT_EQ(img.At(6, 3), 0);  // y centre 3.5, x centre 3.5: outside the L
  EXPECT_EQ(img.At(8, 3), 1);  // shared pixel (3.5, 1.5): the earlier polygon keeps it
  EXPECT_EQ(img.At(7, 9), 2);
}

TEST(RasterizeRooms, RoundTripsWithGroundTruthScore) {
  // A detection drawn exactly on a true room's pixel edges scores 1 everywhere.
  const int w = 40, h = 20;
  const double res = 0.05;
  const LabelImage truth = Columns(w, h, {{0, 9, 1}, {10, 39, 2}});
  const Ring2 a = {Vec2(0, 0), Vec2(10 * res, 0), Vec2(10 * res, h * res), Vec2(0, h * res)};
  const Ring2 b = {Vec2(10 * res, 0), Vec2(40 * res, 0), Vec2(40 * res, h * res),
                   Vec2(10 * res, h * res)};
  const LabelImage detected = RasterizeRooms({a, b}, w, h, res);
  const SegmentationScore s = Score(detected, truth, AllFree(w, h));
  EXPECT_NEAR(s.precision_room_mean, 1.0, kEps);
  EXPECT_NEAR(s.recall_pixel, 1.0, kEps);
  EXPECT_NEAR(s.mean_iou, 1.0, kEps);
}

TEST(WriteRoomsPicture, WritesAReadablePng) {
  const int w = 40, h = 20;
  GrayImage map;
  map.width = w;
  map.height = h;
  map.pixels.assign(static_cast<std::size_t>(w) * h, 255);
  for (int c = 0; c < w; ++c) map.pixels[static_cast<std::size_t>(c)] = 0;
  const LabelImage truth = Columns(w, h, {{0, 9, 1}, {10, 39, 2}});
  const Ring2 a = {Vec2(0.1, 0.1), Vec2(1.0, 0.1), Vec2(1.0, 0.8), Vec2(0.1, 0.8)};
  const LabelImage detected = RasterizeRooms({a}, w, h, 0.05);
  const std::string path = TempPath("picture.png");
  WriteRoomsPicture(path, map, truth, detected, {a}, 0.05, {"test", "P 1.00"});
  const GrayImage back = ReadGrayPng(path);
  EXPECT_GE(back.width, w);
  EXPECT_GT(back.height, h);
  EXPECT_THROW(WriteRoomsPicture("/nonexistent/dir/p.png", map, truth, detected, {a}, 0.05, {}),
               std::runtime_error);
}

}  // namespace
}  // namespace roomex::sim

// Scoring a room segmentation against a ground-truth segmentation of a floor plan, the
// way the published comparisons do (Bormann et al. 2016, "Room segmentation: survey,
// implementation, and analysis"; the ROSE2 evaluation):
//   - every detected room is matched to the ground-truth room it overlaps most;
//     its precision = overlap / detected-room area (0 when it overlaps no true room);
//   - every ground-truth room is matched to the detected room it overlaps most;
//     its recall = overlap / true-room area (0 when nothing overlaps it), and its
//     IoU = overlap / (true area + detected area - overlap) (0 when nothing overlaps it);
//   - the room means average those per room; the pixel-pooled values divide the sums of
//     the overlaps by the sums of the areas.
// Areas are counted in pixels of a label image, and only on the pixels of `free_mask`
// (the free pixels of the plain floor plan), for both the detected and the true rooms.
//
// Images are row-major, row 0 at the top. A pixel (r, c) of an image with `height` rows
// has its centre at x = (c + 0.5) * res, y = (height - 1 - r + 0.5) * res in the world
// frame, the convention of LoadFloorPlanPng (sim/world_png.cc).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "stages/types.h"

namespace roomex::sim {

// One label per pixel: 0 = no room, 1..count = a room.
struct LabelImage {
  int width = 0;
  int height = 0;
  int count = 0;            // labels are 1..count (a label may own no pixel)
  std::vector<int> labels;  // width * height, row-major, row 0 at the top
  int At(int row, int col) const { return labels[static_cast<std::size_t>(row) * width + col]; }
};

// An 8-bit grayscale image, row-major, row 0 at the top.
struct GrayImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;
};

// Reads any image OpenCV reads as 8-bit grayscale (colour and alpha are dropped).
// Throws std::runtime_error naming `path`.
GrayImage ReadGrayPng(const std::string& path);

// 1 where the pixel is > `free_threshold` (the floor-plan convention: 255 = free), else 0.
std::vector<std::uint8_t> FreeMask(const GrayImage& image, int free_threshold = 250);

// The 8-connected regions of the non-zero pixels of `mask` (width x height); regions of
// `min_pixels` pixels or fewer are dropped. Labels are 1..count in the order of each
// region's first pixel in row-major order.
LabelImage LabelRegions(const std::vector<std::uint8_t>& mask, int width, int height,
                        int min_pixels);

// The ground-truth rooms of a `NAME_gt_segmentation.png` (room borders drawn in black):
// the 8-connected regions of pixels > 250, without those of `min_pixels` pixels or fewer.
// Throws std::runtime_error naming the file.
LabelImage GroundTruthRooms(const std::string& gt_png_path, int min_pixels = 100);

// Rasterises world-frame polygons (any orientation, even-odd fill) onto a width x height
// image of `resolution_m` metres per pixel: a pixel belongs to a polygon when its centre
// lies inside (a centre exactly on a left or bottom edge is inside, on a right or top
// edge outside). Polygon i gets label i + 1; where polygons overlap, the earlier one keeps
// the pixel. Polygons with fewer than 3 vertices own no pixel.
LabelImage RasterizeRooms(const std::vector<Ring2>& polygons, int width, int height,
                          double resolution_m);

// Per detected room or per ground-truth room: its area, its best match and their overlap.
struct RoomMatch {
  int label = 0;          // the room's label in its own image
  int area_px = 0;        // its pixels on the free mask
  int match = 0;          // label of the room in the other image it overlaps most (0 = none)
  int match_area_px = 0;  // that room's pixels on the free mask
  int overlap_px = 0;     // pixels the two share
  double ratio = 0.0;     // overlap / area: precision (detected) or recall (true room)
  double iou = 0.0;       // overlap / union
};

struct SegmentationScore {
  int detected_rooms = 0;  // detected rooms with at least one free pixel
  int gt_rooms = 0;        // true rooms with at least one free pixel
  // 0 when there is no detected (for precision) or no true room (for recall, IoU).
  double precision_room_mean = 0.0;
  double precision_pixel = 0.0;
  double recall_room_mean = 0.0;
  double recall_pixel = 0.0;
  double mean_iou = 0.0;            // over true rooms, IoU with the best-matching detected room
  std::vector<RoomMatch> detected;  // one per detected room counted above
  std::vector<RoomMatch> truth;     // one per true room counted above
};

// Scores `detected` against `truth`; both images and `free_mask` must have the same size
// (throws std::invalid_argument otherwise). Ties in the matching go to the lower label.
SegmentationScore Score(const LabelImage& detected, const LabelImage& truth,
                        const std::vector<std::uint8_t>& free_mask);

// The true rooms an explorer starting at pixel (start_row, start_col) could enter at all:
// a room counts when one of its free pixels is 4-connected to the start through pixels
// of `free_mask` (a point robot, through gaps of any width, so every room a robot could
// enter counts). Returns one flag per label 0..truth.count (entry 0 unused); all false
// when the start pixel is outside the image or not free. Sizes as for Score.
std::vector<char> RoomsConnectedToStart(const LabelImage& truth,
                                        const std::vector<std::uint8_t>& free_mask,
                                        int start_row, int start_col);

// The mean recall over the true rooms of `score` whose flag in `keep` (indexed by label)
// is set, and how many those are; 0 when none is.
struct RecallOver {
  double recall_room_mean = 0.0;
  int rooms = 0;
};
RecallOver MeanRecallOver(const SegmentationScore& score, const std::vector<char>& keep);

// A picture of a segmentation result, written as PNG (OpenCV): the non-free pixels of
// `map` in its own grey (darkened), free pixels white, true rooms in light pastel colours, detected
// rooms as a translucent fill (on free pixels) and an outline (`polygons`, world frame, drawn with
// `resolution_m`) in a saturated colour with their number; `caption` lines above the map. Throws
// std::runtime_error naming `path` when it cannot be written.
void WriteRoomsPicture(const std::string& path, const GrayImage& map, const LabelImage& truth,
                       const LabelImage& detected, const std::vector<Ring2>& polygons,
                       double resolution_m, const std::vector<std::string>& caption);

}  // namespace roomex::sim

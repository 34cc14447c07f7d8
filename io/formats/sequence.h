// A recorded scan sequence in a folder: one point cloud per scan position plus poses,
// read one scan at a time (the points of only one scan are in memory).
//
// Scans: *.pcd (ascii, binary, binary_compressed), *.ply, or 3DTK scanNNN.3d, in DIR or,
// when it holds them, DIR/scans (the layout `roomex explore` writes). One format per
// folder; files are taken in natural order (scan2 before scan10).
// Poses (SequenceOptions::pose_source):
//   viewpoint  the VIEWPOINT of each PCD;
//   kitti/tum  a pose file, one pose per scan in the same order: SequenceOptions::pose_file,
//              or the first of poses.txt, poses.kitti, poses.tum, trajectory.txt,
//              groundtruth.txt found in the scan folder or DIR;
//   3dtk       scanNNN.frames (last line, the registered pose) when every scan has one,
//              else scanNNN.pose;
//   auto       3dtk for .3d scans that have them; else a pose file when there is one
//              (it is more precise than a VIEWPOINT, written as floats); else the PCD
//              VIEWPOINTs. pose_note() says which and why.
//   3dtk_odometry  scanNNN.pose always (the robot's odometry, to be registered), even when
//              registered .frames are there.
// A run folder written by `roomex explore` reads back with the same points and poses.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "io/formats/pcd_header.h"  // FormatError
#include "stages/types.h"

namespace roomex::io {

enum class PoseSource { kAuto, kViewpoint, kKitti, kTum, k3dtk, k3dtkOdometry };
const char* ToString(PoseSource source);  // "auto", "viewpoint", "kitti", "tum", "3dtk",
                                          // "3dtk_odometry"
// Parses a flag value auto|viewpoint|kitti|tum|3dtk|3dtk_odometry; throws
// std::invalid_argument.
PoseSource ParsePoseSource(const std::string& text);

enum class ScanFormat { kPcd, kPly, k3dtk };
const char* ToString(ScanFormat format);  // "pcd", "ply", "3dtk"

struct SequenceOptions {
  PoseSource pose_source = PoseSource::kAuto;  // where the poses come from
  std::string pose_file;                       // KITTI/TUM file; empty: looked for
  double world_z_offset_m = 0.0;  // m, added to every pose's z: for recordings whose
                                  // origin is not on the floor (3DTK: the first sensor)
  void Validate() const;          // throws std::invalid_argument naming the field
};

struct SequenceScan {
  Scan scan;                            // id, stamp_s, T_world_sensor, points_sensor
  std::string path;                     // the scan's file
  std::uint64_t points_in_file = 0;     // NaN points included
  std::uint64_t dropped_nonfinite = 0;  // NaN or infinite points left out
};

class SequenceReader {
 public:
  // Finds the scans and the pose source and reads every pose (no points yet). Throws
  // FormatError for a malformed pose file or PCD header (naming the file), and for poses
  // that do not match the scans one to one; std::runtime_error for a folder without scans;
  // std::invalid_argument for bad options.
  explicit SequenceReader(const std::string& dir, const SequenceOptions& options = {});

  ScanFormat scan_format() const { return format_; }
  PoseSource pose_source() const { return source_; }  // never kAuto
  const std::string& pose_note() const { return note_; }  // "kitti: poses.txt (...)" and why
  const std::string& scan_dir() const { return scan_dir_; }
  std::size_t size() const { return paths_.size(); }
  const std::vector<std::string>& scan_paths() const { return paths_; }
  // Scan ids: the number in each file name when they increase, else the index. Stamps:
  // the TUM stamps, else the id in seconds.
  const std::vector<int>& ids() const { return ids_; }
  const std::vector<Eigen::Isometry3d>& poses() const { return poses_; }

  // Entries of the scan folder named like scans that are not regular files (a FIFO, a
  // link to a device, a link loop): never opened, each with the reason.
  struct NotAFile {
    std::string path;
    std::string reason;
  };
  const std::vector<NotAFile>& not_files() const { return not_files_; }

  // Reads scan `index` (0-based). Throws FormatError naming the file.
  SequenceScan Read(std::size_t index) const;
  // The scan after the last one returned, or nullopt after the last scan.
  std::optional<SequenceScan> Next();

 private:
  void FindScans(const std::string& dir);
  void ChoosePoseSource(const std::string& dir, const SequenceOptions& options);
  void ReadPoses(const SequenceOptions& options);

  ScanFormat format_ = ScanFormat::kPcd;
  PoseSource source_ = PoseSource::kAuto;
  std::string note_;
  std::string scan_dir_;
  std::string pose_file_;
  bool use_frames_ = false;  // 3dtk: .frames rather than .pose
  std::vector<std::string> paths_;
  std::vector<NotAFile> not_files_;
  std::vector<int> ids_;
  std::vector<double> stamps_s_;
  std::vector<Eigen::Isometry3d> poses_;
  std::size_t next_ = 0;
};

}  // namespace roomex::io

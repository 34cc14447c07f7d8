#include "io/formats/sequence.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "io/formats/pcd.h"
#include "io/formats/ply.h"
#include "io/formats/poses.h"

namespace roomex::io {
namespace fs = std::filesystem;

namespace {

const char* const kPoseFileNames[] = {"poses.txt", "poses.kitti", "poses.tum", "trajectory.txt",
                                      "groundtruth.txt"};

std::string Ext(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

// Natural order: runs of digits compare by value, so scan2 comes before scan10.
bool NaturalLess(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t i2 = i, j2 = j;
      while (i2 < a.size() && a[i2] == '0') ++i2;
      while (j2 < b.size() && b[j2] == '0') ++j2;
      std::size_t ie = i2, je = j2;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      if (ie - i2 != je - j2) return ie - i2 < je - j2;
      const int c = a.compare(i2, ie - i2, b, j2, je - j2);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j || (a.size() - i == b.size() - j && a < b);
}

// The last run of digits in a file's stem, or -1.
long long TrailingNumber(const std::string& stem) {
  std::size_t end = stem.size();
  while (end > 0 && !std::isdigit(static_cast<unsigned char>(stem[end - 1]))) --end;
  std::size_t start = end;
  while (start > 0 && std::isdigit(static_cast<unsigned char>(stem[start - 1]))) --start;
  if (start == end || end - start > 9) return -1;
  return std::stoll(stem.substr(start, end - start));
}

// The scan files of one folder, by format.
struct Listing {
  std::vector<std::string> pcd, ply, uos;
  std::vector<std::pair<std::string, std::string>> not_files;  // path, why
  std::size_t total() const { return pcd.size() + ply.size() + uos.size(); }
};

Listing List(const fs::path& dir) {
  Listing l;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string ext = Ext(e.path());
    const std::string name = e.path().filename().string();
    const bool scan_like = ext == ".pcd" || ext == ".ply" || (ext == ".3d" && name.rfind("scan", 0) == 0);
    std::error_code st_ec;
    const fs::file_status st = fs::status(e.path(), st_ec);  // follows symlinks
    if (!fs::is_regular_file(st)) {
      // A FIFO would block the reader, a link to /dev/zero never end, a link loop fail:
      // a scan-named entry that is not a regular file is listed as skipped, never opened.
      if (scan_like && !fs::is_directory(st))
        l.not_files.emplace_back(e.path().string(),
                                 st_ec ? "cannot be read: " + st_ec.message()
                                 : fs::is_fifo(st)      ? "a FIFO, not a regular file"
                                 : fs::exists(st)       ? "not a regular file (a device or socket)"
                                                        : "a dangling link");
      continue;
    }
    if (ext == ".pcd") l.pcd.push_back(e.path().string());
    else if (ext == ".ply") l.ply.push_back(e.path().string());
    else if (ext == ".3d" && name.rfind("scan", 0) == 0) l.uos.push_back(e.path().string());
  }
  return l;
}

fs::path WithExtension(const std::string& path, const char* ext) {
  fs::path p(path);
  p.replace_extension(ext);
  return p;
}

bool AllExist(const std::vector<std::string>& paths, const char* ext, std::string* missing) {
  for (const std::string& p : paths) {
    if (!fs::is_regular_file(WithExtension(p, ext))) {
      *missing = WithExtension(p, ext).filename().string();
      return false;
    }
  }
  return true;
}

}  // namespace

const char* ToString(PoseSource s) {
  switch (s) {
    case PoseSource::kAuto: return "auto";
    case PoseSource::kViewpoint: return "viewpoint";
    case PoseSource::kKitti: return "kitti";
    case PoseSource::kTum: return "tum";
    case PoseSource::k3dtk: return "3dtk";
    case PoseSource::k3dtkOdometry: return "3dtk_odometry";
  }
  return "?";
}

PoseSource ParsePoseSource(const std::string& text) {
  for (PoseSource s : {PoseSource::kAuto, PoseSource::kViewpoint, PoseSource::kKitti,
                       PoseSource::kTum, PoseSource::k3dtk, PoseSource::k3dtkOdometry})
    if (text == ToString(s)) return s;
  throw std::invalid_argument("pose source '" + text +
                              "' is not one of auto, viewpoint, kitti, tum, 3dtk, 3dtk_odometry");
}

const char* ToString(ScanFormat f) {
  switch (f) {
    case ScanFormat::kPcd: return "pcd";
    case ScanFormat::kPly: return "ply";
    case ScanFormat::k3dtk: return "3dtk";
  }
  return "?";
}

void SequenceOptions::Validate() const {
  if (!pose_file.empty() && pose_source != PoseSource::kAuto &&
      pose_source != PoseSource::kKitti && pose_source != PoseSource::kTum)
    throw std::invalid_argument(std::string("SequenceOptions.pose_file: a pose file is only read "
                                            "with pose_source auto, kitti or tum, not ") +
                                ToString(pose_source));
  if (!std::isfinite(world_z_offset_m))
    throw std::invalid_argument("SequenceOptions.world_z_offset_m: must be finite");
}

SequenceReader::SequenceReader(const std::string& dir, const SequenceOptions& options) {
  options.Validate();
  FindScans(dir);
  ChoosePoseSource(dir, options);
  ReadPoses(options);
}

void SequenceReader::FindScans(const std::string& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error(dir + ": not a folder");
  Listing l;
  scan_dir_ = dir;
  if (fs::is_directory(fs::path(dir) / "scans")) {
    l = List(fs::path(dir) / "scans");
    if (l.total() > 0) scan_dir_ = (fs::path(dir) / "scans").string();
  }
  if (l.total() == 0) l = List(dir);
  for (const auto& [path, why] : l.not_files) not_files_.push_back({path, path + ": " + why});
  const int formats = !l.pcd.empty() + !l.ply.empty() + !l.uos.empty();
  if (formats == 0)
    throw std::runtime_error(dir + ": no scans (*.pcd, *.ply or scanNNN.3d) in it or in its scans/");
  if (formats > 1)
    throw std::runtime_error(scan_dir_ + ": scans of more than one format (" +
                             std::to_string(l.pcd.size()) + " .pcd, " + std::to_string(l.ply.size()) +
                             " .ply, " + std::to_string(l.uos.size()) + " .3d); keep one per folder");
  format_ = !l.pcd.empty() ? ScanFormat::kPcd : !l.ply.empty() ? ScanFormat::kPly : ScanFormat::k3dtk;
  paths_ = !l.pcd.empty() ? l.pcd : !l.ply.empty() ? l.ply : l.uos;
  std::sort(paths_.begin(), paths_.end(), [](const std::string& a, const std::string& b) {
    return NaturalLess(fs::path(a).filename().string(), fs::path(b).filename().string());
  });
  // Ids from the file names when they strictly increase, else the index.
  std::vector<long long> numbers;
  for (const std::string& p : paths_) numbers.push_back(TrailingNumber(fs::path(p).stem().string()));
  bool use_numbers = true;
  for (std::size_t i = 0; i < numbers.size(); ++i)
    if (numbers[i] < 0 || (i > 0 && numbers[i] <= numbers[i - 1])) use_numbers = false;
  for (std::size_t i = 0; i < paths_.size(); ++i)
    ids_.push_back(use_numbers ? static_cast<int>(numbers[i]) : static_cast<int>(i));
}

void SequenceReader::ChoosePoseSource(const std::string& dir, const SequenceOptions& options) {
  // The pose file, given or found.
  std::string found_why;
  if (!options.pose_file.empty()) {
    pose_file_ = options.pose_file;
    if (!fs::is_regular_file(pose_file_))
      throw std::runtime_error(pose_file_ + ": pose file not found");
    found_why = "given";
  } else {
    for (const std::string& folder : {scan_dir_, dir}) {
      for (const char* name : kPoseFileNames) {
        const fs::path p = fs::path(folder) / name;
        if (pose_file_.empty() && fs::is_regular_file(p)) pose_file_ = p.string();
      }
    }
    found_why = "found beside the scans";
  }
  std::string kind_why;
  const PoseFileKind kind =
      pose_file_.empty() ? PoseFileKind::kUnknown : DetectPoseFileKind(pose_file_, &kind_why);
  std::string no_frames, no_pose;
  const bool all_frames = format_ == ScanFormat::k3dtk && AllExist(paths_, ".frames", &no_frames);
  const bool all_pose = format_ == ScanFormat::k3dtk && AllExist(paths_, ".pose", &no_pose);
  const std::string n = std::to_string(paths_.size());

  source_ = options.pose_source;
  if (source_ == PoseSource::kAuto) {
    if (all_frames || all_pose) source_ = PoseSource::k3dtk;
    else if (kind == PoseFileKind::kKitti) source_ = PoseSource::kKitti;
    else if (kind == PoseFileKind::kTum) source_ = PoseSource::kTum;
    else if (!pose_file_.empty())
      throw FormatError(pose_file_ + ": not a KITTI or TUM pose file: " + kind_why);
    else if (format_ == ScanFormat::kPcd) source_ = PoseSource::kViewpoint;
    else if (format_ == ScanFormat::k3dtk)
      throw std::runtime_error(scan_dir_ + ": no pose source: " + no_pose +
                               " is missing and there is no poses.txt (KITTI) or TUM file");
    else
      throw std::runtime_error(scan_dir_ + ": no pose source for PLY scans: add poses.txt "
                               "(KITTI) or a TUM file, or name one with the pose file option");
    note_ = "auto: ";
  }
  switch (source_) {
    case PoseSource::kViewpoint:
      if (format_ != ScanFormat::kPcd)
        throw std::runtime_error(scan_dir_ + ": viewpoint poses need PCD scans, these are " +
                                 ToString(format_));
      note_ += "viewpoint: the VIEWPOINT of each of the " + n + " PCD files";
      if (options.pose_source == PoseSource::kAuto) note_ += " (no pose file beside the scans)";
      break;
    case PoseSource::kKitti:
    case PoseSource::kTum: {
      const bool kitti = source_ == PoseSource::kKitti;
      if (pose_file_.empty())
        throw std::runtime_error(scan_dir_ + ": " + ToString(source_) +
                                 " poses asked for, but there is no pose file (poses.txt, ...)");
      if (kind != (kitti ? PoseFileKind::kKitti : PoseFileKind::kTum))
        throw FormatError(pose_file_ + ": not a " + (kitti ? "KITTI" : "TUM") + " pose file: " +
                          kind_why);
      note_ += std::string(ToString(source_)) + ": " + pose_file_ + " (" + found_why + "; " +
               kind_why + ")";
      if (options.pose_source == PoseSource::kAuto && format_ == ScanFormat::kPcd)
        note_ += ", preferred to the PCD VIEWPOINTs, which are floats";
      break;
    }
    case PoseSource::k3dtk:
      if (format_ != ScanFormat::k3dtk)
        throw std::runtime_error(scan_dir_ + ": 3dtk poses need scanNNN.3d scans, these are " +
                                 ToString(format_));
      if (!all_frames && !all_pose)
        throw std::runtime_error(scan_dir_ + ": 3dtk poses: " + no_pose + " is missing (and " +
                                 no_frames + ")");
      use_frames_ = all_frames;
      note_ += all_frames ? "3dtk: scanNNN.frames of all " + n +
                                " scans (the last line, the final registered pose)"
                          : "3dtk: scanNNN.pose of all " + n + " scans (odometry; " + no_frames +
                                " is missing, so no registered .frames)";
      break;
    case PoseSource::k3dtkOdometry:
      if (format_ != ScanFormat::k3dtk)
        throw std::runtime_error(scan_dir_ + ": 3dtk_odometry poses need scanNNN.3d scans, these "
                                 "are " + std::string(ToString(format_)));
      if (!all_pose) throw std::runtime_error(scan_dir_ + ": 3dtk_odometry poses: " + no_pose + " is missing");
      use_frames_ = false;
      note_ += "3dtk_odometry: scanNNN.pose of all " + n + " scans (the robot's odometry)";
      break;
    case PoseSource::kAuto:
      break;
  }
}

void SequenceReader::ReadPoses(const SequenceOptions& options) {
  stamps_s_.assign(ids_.begin(), ids_.end());
  if (source_ == PoseSource::kViewpoint) {
    bool all_identity = true;
    for (const std::string& p : paths_) {
      poses_.push_back(ViewpointPose(ReadPcdHeader(p)));
      all_identity = all_identity && poses_.back().isApprox(Eigen::Isometry3d::Identity(), 1e-12);
    }
    if (all_identity && paths_.size() > 1)
      note_ += "; every VIEWPOINT is the identity, so the scans are taken as registered already";
  } else if (source_ == PoseSource::k3dtk || source_ == PoseSource::k3dtkOdometry) {
    for (const std::string& p : paths_)
      poses_.push_back(use_frames_ ? Read3dtkFrames(WithExtension(p, ".frames").string())
                                   : Read3dtkPose(WithExtension(p, ".pose").string()));
  } else {
    if (source_ == PoseSource::kKitti) {
      poses_ = ReadKittiPoses(pose_file_);
    } else {
      const std::vector<StampedPose> tum = ReadTumPoses(pose_file_);
      stamps_s_.clear();
      for (const StampedPose& s : tum) {
        poses_.push_back(s.T_world_sensor);
        stamps_s_.push_back(s.stamp_s);
      }
    }
    if (poses_.size() != paths_.size())
      throw FormatError(pose_file_ + ": has " + std::to_string(poses_.size()) + " poses for " +
                        std::to_string(paths_.size()) + " scans in " + scan_dir_ +
                        (poses_.size() < paths_.size() ? " (too few)" : " (too many)") +
                        "; one pose per scan, in the scans' order");
  }
  for (Eigen::Isometry3d& T : poses_) T.translation().z() += options.world_z_offset_m;
}

SequenceScan SequenceReader::Read(std::size_t index) const {
  if (index >= paths_.size())
    throw std::out_of_range("SequenceReader::Read: scan " + std::to_string(index) + " of " +
                            std::to_string(paths_.size()));
  SequenceScan out;
  out.path = paths_[index];
  if (format_ == ScanFormat::kPcd) {
    PcdScan s = ReadPcd(out.path);
    out.scan.points_sensor = s.points_sensor;
    out.points_in_file = s.points_in_file;
    out.dropped_nonfinite = s.dropped_nonfinite;
  } else if (format_ == ScanFormat::kPly) {
    PlyCloud s = ReadPly(out.path);
    out.scan.points_sensor = s.points;
    out.points_in_file = s.vertices_in_file;
    out.dropped_nonfinite = s.dropped_nonfinite;
  } else {
    UosScan s = Read3dtkScan(out.path);
    out.scan.points_sensor = s.points_sensor;
    out.points_in_file = s.points_in_file;
    out.dropped_nonfinite = s.dropped_nonfinite;
  }
  out.scan.id = ids_[index];
  out.scan.stamp_s = stamps_s_[index];
  out.scan.T_world_sensor = poses_[index];
  Cloud& cloud = *out.scan.points_sensor;
  const Eigen::Vector3d t = poses_[index].translation();
  cloud.sensor_origin_ = Eigen::Vector4f(t.x(), t.y(), t.z(), 0.0f);
  cloud.sensor_orientation_ = Eigen::Quaternionf(poses_[index].rotation().cast<float>());
  return out;
}

std::optional<SequenceScan> SequenceReader::Next() {
  if (next_ >= paths_.size()) return std::nullopt;
  return Read(next_++);
}

}  // namespace roomex::io

// Helpers of the serve / feed tests: recorded sequences, a raw driver, child processes.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "apps/explore.h"
#include "io/net/frame.h"
#include "io/net/messages.h"
#include "io/report/run_folder.h"
#include "io/formats/sequence.h"
#include "io/net/socket.h"

extern char** environ;

namespace roomex::app::serve_testing {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
inline const std::string kSrc = ROOMEX_SOURCE_DIR;

// A folder that is removed when the test process ends.
struct ScopedDir {
  std::string path;
  ~ScopedDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

// `name` in a folder of this test process's own (CTest runs tests in parallel processes,
// and other build trees may run the same tests at the same time), removed at its end.
inline std::string TempPath(const std::string& name) {
  static const ScopedDir root{[] {
    const fs::path p =
        fs::path(::testing::TempDir()) / ("roomex_serve_test_" + std::to_string(getpid()));
    fs::create_directories(p);
    return p.string();
  }()};
  return (fs::path(root.path) / name).string();
}

inline double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The pipeline config for drivers that replay CycledScans: the robot "never goes where
// it is told" there, so the loop and stall guards (explore.max_goal_repeats,
// explore.stall_scans) would rightly end the exploration; these tests are about the
// server and want every scan processed.
inline const std::string& ReplayConfig() {
  static const std::string path = [] {
    const std::string p = TempPath("replay_config.yaml");
    std::ofstream(p) << "sensor: scanner360\nexplore:\n  max_goal_repeats: 100\n"
                        "  stall_scans: 0\n";
    return p;
  }();
  return path;
}

// The scans of a simulated exploration of data/worlds/two_rooms.yaml (4 scans), recorded
// once per test process by `explore` itself.
inline const std::string& TwoRoomsSequence() {
  static const std::string dir = [] {
    ExploreArgs a;
    a.world_path = kSrc + "/data/worlds/two_rooms.yaml";
    a.config_path = kSrc + "/configs/default.yaml";
    a.out_dir = TempPath("two_rooms_sequence");
    fs::remove_all(a.out_dir);
    a.quiet = true;
    a.figure_per_scan = false;
    a.score_coverage = false;
    a.oracle = false;
    a.export_models = false;
    std::ostringstream progress;
    RunSimulatedExploration(a, progress);
    return a.out_dir;
  }();
  return dir;
}

// The scans of TwoRoomsSequence(), read into memory.
inline std::vector<Scan> TwoRoomsScans() {
  io::SequenceReader reader(TwoRoomsSequence());
  std::vector<Scan> out;
  for (std::size_t i = 0; i < reader.size(); ++i) out.push_back(reader.Read(i).scan);
  return out;
}

// `n` scans with ids and stamps 0..n-1 that cycle through the first three two-rooms
// scans: a session longer than the exploration (the robot going round again) that never
// ends in exploration_done (the last goal is never scanned from).
inline std::vector<Scan> CycledScans(int n) {
  std::vector<Scan> base = TwoRoomsScans();
  base.resize(3);
  std::vector<Scan> out;
  for (int i = 0; i < n; ++i) {
    Scan s = base[static_cast<std::size_t>(i) % base.size()];
    s.id = i;
    s.stamp_s = i;
    out.push_back(s);
  }
  return out;
}

// Writes `scans` as a recorded sequence folder (the layout `explore` writes).
inline std::string WriteSequence(const std::vector<Scan>& scans, const std::string& name) {
  const std::string dir = TempPath(name);
  fs::remove_all(dir);
  {
    io::RunFolder folder(dir, "");
    for (const Scan& s : scans) folder.WriteScan(s);
  }
  return dir;
}

inline std::string ScanFrame(const Scan& s) {
  return io::EncodeFrame(io::MessageType::kScan, io::EncodeScan(s));
}

// A driver speaking the protocol by hand, to send what `feed` never would.
class RawDriver {
 public:
  explicit RawDriver(uint16_t port)
      : conn_(io::TcpConnection::Connect(io::Endpoint{"127.0.0.1", port}, 5000)) {
    const std::optional<io::Frame> f = Next(30.0);
    if (!f || f->type != io::MessageType::kHello) {
      ADD_FAILURE() << "no hello from the server";
      return;
    }
    std::string error;
    if (io::DecodeHello(f->payload, &hello_, &error) != io::PayloadStatus::kOk)
      ADD_FAILURE() << error;
  }
  const io::HelloMessage& hello() const { return hello_; }
  io::TcpConnection& connection() { return conn_; }

  bool Send(const std::string& bytes) { return conn_.WriteAll(bytes, 30000) == io::IoStatus::kOk; }

  // The next frame that is not a heartbeat (heartbeats are counted), or nullopt when the
  // connection closed or `timeout_s` passed.
  std::optional<io::Frame> Next(double timeout_s) {
    const Clock::time_point t0 = Clock::now();
    while (SecondsSince(t0) < timeout_s) {
      while (!frames_.empty()) {
        io::Frame f = std::move(frames_.front());
        frames_.erase(frames_.begin());
        if (f.type == io::MessageType::kHeartbeat) {
          ++heartbeats_;
          continue;
        }
        return f;
      }
      if (closed_) return std::nullopt;
      std::string chunk;
      const io::IoStatus st = conn_.Read(&chunk, 50);
      if (st == io::IoStatus::kClosed) {
        closed_ = true;
        continue;
      }
      if (st == io::IoStatus::kOk) {
        io::FrameDecoder::Result r = decoder_.Feed(chunk);
        for (io::Frame& f : r.frames) frames_.push_back(std::move(f));
      }
    }
    return std::nullopt;
  }
  // The next frame of `type`, collecting acks and decisions met on the way.
  std::optional<io::Frame> NextOf(io::MessageType type, double timeout_s) {
    const Clock::time_point t0 = Clock::now();
    while (SecondsSince(t0) < timeout_s) {
      std::optional<io::Frame> f = Next(timeout_s - SecondsSince(t0));
      if (!f) return std::nullopt;
      Collect(*f);
      if (f->type == type) return f;
    }
    return std::nullopt;
  }
  // Reads until the server closes the connection (or the timeout): true if it closed.
  bool UntilClosed(double timeout_s) {
    const Clock::time_point t0 = Clock::now();
    while (!closed_ && SecondsSince(t0) < timeout_s) {
      std::optional<io::Frame> f = Next(0.2);
      if (f) Collect(*f);
    }
    return closed_;
  }
  io::AckMessage Ack(double timeout_s = 60.0) {
    io::AckMessage a;
    a.scan_id = -999;
    const std::optional<io::Frame> f = NextOf(io::MessageType::kAck, timeout_s);
    if (!f) ADD_FAILURE() << "no ack";
    else a = acks_.back();
    return a;
  }

  std::vector<io::AckMessage> acks_;
  std::vector<io::DecisionMessage> decisions_;
  std::vector<std::string> errors_;
  int heartbeats_ = 0;
  bool closed_ = false;

 private:
  void Collect(const io::Frame& f) {
    std::string error;
    if (f.type == io::MessageType::kAck) {
      io::AckMessage a;
      if (io::DecodeAck(f.payload, &a, &error) == io::PayloadStatus::kOk) acks_.push_back(a);
      else ADD_FAILURE() << error;
    } else if (f.type == io::MessageType::kDecision) {
      io::DecisionMessage d;
      if (io::DecodeDecision(f.payload, &d, &error) == io::PayloadStatus::kOk) decisions_.push_back(d);
      else ADD_FAILURE() << error;
    } else if (f.type == io::MessageType::kError) {
      errors_.push_back(f.payload);
    }
  }

  io::TcpConnection conn_;
  io::FrameDecoder decoder_;
  std::vector<io::Frame> frames_;
  io::HelloMessage hello_;
};

// A child process with its stdout and stderr in `log`.
inline pid_t Spawn(const std::vector<std::string>& args, const std::string& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0].c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    ADD_FAILURE() << "posix_spawn " << args[0] << ": " << rc;
    return -1;
  }
  return pid;
}

// Kills and reaps a child still running when the test leaves the scope (a failed
// ASSERT must not leave a server behind).
class ChildGuard {
 public:
  explicit ChildGuard(pid_t pid) : pid_(pid) {}
  ~ChildGuard() {
    int status = 0;
    if (pid_ > 0 && waitpid(pid_, &status, WNOHANG) == 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status, 0);
    }
  }
  ChildGuard(const ChildGuard&) = delete;
  ChildGuard& operator=(const ChildGuard&) = delete;

 private:
  pid_t pid_;
};

// The child's exit code, or -1 when it was killed by a signal, or -2 when it is still
// running after `timeout_s` (it is then killed).
inline int WaitExit(pid_t pid, double timeout_s) {
  const Clock::time_point t0 = Clock::now();
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (r < 0) return -3;
    if (SecondsSince(t0) > timeout_s) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -2;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

inline std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The port a child `roomex serve --port-file` wrote, waiting for it (0 if the child
// exited or nothing came within `timeout_s`).
inline uint16_t WaitForPortFile(const std::string& path, pid_t pid, double timeout_s) {
  const Clock::time_point t0 = Clock::now();
  while (SecondsSince(t0) < timeout_s) {
    const std::string text = Slurp(path);
    if (!text.empty() && text.back() == '\n') return static_cast<uint16_t>(std::stoi(text));
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return 0;
}

inline int CountLines(const std::string& path) {
  std::ifstream in(path);
  std::string l;
  int n = 0;
  while (std::getline(in, l)) ++n;
  return n;
}

}  // namespace roomex::app::serve_testing

#include "apps/serve.h"

#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <cctype>
#include <fstream>
#include <sstream>

#include "apps/flags.h"
#include "apps/session.h"
#include "io/config/config.h"

namespace roomex::app {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::size_t kReadChunkBytes = 64 * 1024;  // bytes taken from the socket at a time
constexpr int kPollMs = 50;                          // ms; how often the loops look around

int Ms(double seconds) { return static_cast<int>(std::lround(seconds * 1000.0)); }

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The id of a scan payload too damaged to decode, when its first 8 bytes still hold one.
int PeekScanId(const std::string& payload) {
  if (payload.size() < 8) return -1;
  const auto id = static_cast<int64_t>(io::LoadLe64(payload.data()));
  return id >= std::numeric_limits<int>::min() && id <= std::numeric_limits<int>::max()
             ? static_cast<int>(id)
             : -1;
}

std::string Shorten(const std::string& text, std::size_t n = 200) {
  return text.size() <= n ? text : text.substr(0, n) + "...";
}

}  // namespace

void ServeOptions::Validate() const {
  if (out_dir.empty()) throw std::invalid_argument("ServeOptions.out_dir: empty");
  if (max_queue < 1 || max_queue > 10000)
    throw std::invalid_argument("ServeOptions.max_queue: must be in [1, 10000]");
  if (!(idle_timeout_s > 0.0 && idle_timeout_s <= 86400.0))
    throw std::invalid_argument("ServeOptions.idle_timeout_s: must be in (0, 86400] s");
  if (!(heartbeat_interval_s > 0.0 && heartbeat_interval_s < idle_timeout_s))
    throw std::invalid_argument(
        "ServeOptions.heartbeat_interval_s: must be positive and below idle_timeout_s");
  if (!(write_timeout_s > 0.0 && write_timeout_s <= 86400.0))
    throw std::invalid_argument("ServeOptions.write_timeout_s: must be in (0, 86400] s");
  if (max_message_bytes < io::kScanPayloadHeaderBytes)
    throw std::invalid_argument("ServeOptions.max_message_bytes: smaller than a scan header");
  if (pipeline_delay_ms < 0 || pipeline_delay_ms > 600000)
    throw std::invalid_argument("ServeOptions.pipeline_delay_ms: must be in [0, 600000]");
  if (max_scans && *max_scans < 1)
    throw std::invalid_argument("ServeOptions.max_scans: must be at least 1");
  if (velodyne_pose && !velodyne_port)
    throw std::invalid_argument("ServeOptions.velodyne_pose: given without velodyne_port");
  if (!(handshake_timeout_s > 0.0 && handshake_timeout_s <= 3600.0))
    throw std::invalid_argument("ServeOptions.handshake_timeout_s: must be in (0, 3600] s");
  if (!(min_rate_bytes_s >= 0.0) || !(rate_grace_s > 0.0 && rate_grace_s <= 3600.0))
    throw std::invalid_argument(
        "ServeOptions.min_rate_bytes_s: must be >= 0, rate_grace_s in (0, 3600] s");
  const bool loopback = listen.host == "127.0.0.1" || listen.host == "localhost" ||
                        listen.host == "::1" || listen.host.rfind("127.", 0) == 0;
  if (token_file.empty() && !loopback && !insecure_listen)
    throw std::invalid_argument(
        "--listen " + listen.host + ":" + std::to_string(listen.port) +
        ": anyone who can reach that address could drive this session; listening beyond "
        "loopback needs --token-file (or --insecure-listen to accept that)");
  velodyne.Validate();
}

namespace {
// The shared secret: the first line of a small regular file, at least 16 characters.
std::string ReadToken(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec) || fs::file_size(path, ec) > 4096)
    throw std::runtime_error(path + ": --token-file must be a regular file of at most 4 KiB");
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
  if (line.size() < 16)
    throw std::runtime_error(path + ": the token (its first line) must have at least 16 characters");
  return line;
}

// Constant-time comparison of a presented token with ours.
bool SameToken(const std::string& a, const std::string& b) {
  unsigned diff = a.size() ^ b.size();
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i]) ^
                                                      static_cast<unsigned char>(b[i % std::max<std::size_t>(b.size(), 1)]);
  return diff == 0;
}

// The token a driver's hello presents on a line "token: <secret>", or "".
std::string PresentedToken(const std::string& hello) {
  std::istringstream in(hello);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("token: ", 0) == 0) {
      std::string t = line.substr(7);
      while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
      return t;
    }
  return "";
}
}  // namespace

Server::Server(const ServeOptions& options, std::ostream& log) : options_(options), log_(log) {
  options_.Validate();
  if (!options_.token_file.empty()) token_ = ReadToken(options_.token_file);
  const std::string config = Resolve(options_.config_path);
  if (!config.empty()) pipeline_ = io::LoadPipelineConfig(config);
  if (options_.mode) pipeline_.explore.mode = *options_.mode;
  if (options_.max_scans) pipeline_.explore.max_scans = *options_.max_scans;
  pipeline_.Validate();

  // The run folder is this server's alone (an flock), before the journal is touched: a
  // second server on the same --out is refused and changes nothing.
  const std::string journal_path = (fs::path(options_.out_dir) / io::kJournalFileName).string();
  std::error_code ec;
  lock_ = io::ClaimRunFolder(options_.out_dir,
                             fs::exists(journal_path, ec) ? io::ExistingRunFolder::kKeep
                             : options_.force             ? io::ExistingRunFolder::kOverwrite
                                                          : io::ExistingRunFolder::kRefuse);
  // The journal is recovered before the Session writes anything: a corrupt journal is
  // refused with the folder untouched.
  // Opening validates the whole journal and cuts a torn tail; the scans are then read
  // again one at a time, so a resume holds one scan in memory, not all of them.
  io::JournalRecovery recovered;
  io::JournalOptions jo;
  jo.keep_recovered_scans = false;
  journal_ = std::make_unique<io::Journal>(journal_path, jo, &recovered);
  if (recovered.status != io::JournalRecovery::Status::kOk) Log(recovered.message);

  // A restart never rewrites the previous run's files before its replay has succeeded:
  // they wait in .previous_run/ and come back if the replay fails.
  const fs::path out(options_.out_dir), previous = out / ".previous_run";
  auto ours = [&](const fs::path& p) {
    const std::string name = p.filename().string();
    return name == io::kJournalFileName || name == io::RunFolderLock::kFileName ||
           name == previous.filename().string();
  };
  if (recovered.records > 0) {
    if (fs::exists(previous)) {
      // An earlier restart failed halfway: what is outside .previous_run/ is its partial
      // output; the run's own files are still inside.
      for (const fs::directory_entry& e : fs::directory_iterator(out))
        if (!ours(e.path())) fs::remove_all(e.path());
    } else {
      fs::create_directories(previous);
      for (const fs::directory_entry& e : fs::directory_iterator(out))
        if (!ours(e.path())) fs::rename(e.path(), previous / e.path().filename());
    }
  }
  try {
    ReplayJournal(recovered);
  } catch (...) {
    session_.reset();
    if (fs::exists(previous)) {
      std::error_code rm;
      for (const fs::directory_entry& e : fs::directory_iterator(out))
        if (!ours(e.path())) fs::remove_all(e.path(), rm);
      for (const fs::directory_entry& e : fs::directory_iterator(previous))
        fs::rename(e.path(), out / e.path().filename(), rm);
      fs::remove_all(previous, rm);
    }
    throw;
  }
  fs::remove_all(previous, ec);
  stats_.resumed_scans = recovered.records;
  resumed_last_id_ = last_id_;
  if (recovered.records > 0)
    Log("resumed " + std::to_string(recovered.records) + " scans from " + journal_->path() +
        " (last scan id " + std::to_string(*last_id_) + ")");

  listener_ = std::make_unique<io::TcpListener>(options_.listen);
  if (options_.velodyne_port) {
    velodyne_ = std::make_unique<io::VelodyneUdpReceiver>(
        io::Endpoint{options_.velodyne_host, *options_.velodyne_port}, options_.velodyne);
    velodyne_pose_ = options_.velodyne_pose;
  }
  if (!options_.port_file.empty())
    io::WriteFileAtomic(options_.port_file, std::to_string(listener_->port()) + "\n");
  Log("roomex serve: mode " + std::string(ToString(pipeline_.explore.mode)) + ", run folder " +
      options_.out_dir + ", listening on " + options_.listen.host + ":" +
      std::to_string(listener_->port()) +
      (velodyne_ ? ", Velodyne on UDP port " + std::to_string(velodyne_->port()) : std::string()));
}

void Server::ReplayJournal(const io::JournalRecovery& recovered) {
  SessionOptions so;
  so.out_dir = options_.out_dir;
  so.claim_run_folder = false;  // held above
  so.name = fs::path(options_.out_dir).filename().string();
  if (so.name.empty()) so.name = "serve";
  so.figure_per_scan = options_.figure_per_scan;
  so.export_models = options_.export_models;
  so.pose_figure = pipeline_.registration.enabled;
  session_ = std::make_unique<Session>(pipeline_, so);

  // Resume: every journaled scan goes through the fresh Session, in order, before any
  // driver can connect; their decisions are in decisions.jsonl and not sent again.
  int after_done = 0;
  if (recovered.records > 0) {
    const io::JournalRecovery replayed =
        io::RecoverJournal(journal_->path(), io::JournalOptions{}, [&](Scan&& scan) {
          ids_.insert(scan.id);
          last_id_ = scan.id;
          last_stamp_s_ = scan.stamp_s;
          ++scans_;
          if (last_done_) {
            ++after_done;  // accepted while the exploration_done scan was being processed
            return;
          }
          if (options_.test_hook) options_.test_hook("replay", scan.id);
          ProcessOne(scan, /*replay=*/true);
        });
    if (replayed.records != recovered.records)
      throw io::JournalError(journal_->path() + ": changed while it was replayed");
  }
  if (after_done > 0)
    Log(journal_->path() + ": " + std::to_string(after_done) +
        " scans journaled after the exploration_done decision are not processed");
}

Server::~Server() {
  stop_ = true;
  finishing_ = true;
  {
    std::lock_guard<std::mutex> serial(journal_mu_);  // see Run()
    std::lock_guard<std::mutex> l(mu_);
    finish_requested_ = true;
  }
  cv_.notify_all();
  if (velodyne_thread_.joinable()) velodyne_thread_.join();
  if (pipeline_thread_.joinable()) pipeline_thread_.join();
}

uint16_t Server::velodyne_port() const { return velodyne_ ? velodyne_->port() : 0; }

ServeStats Server::stats() const {
  std::lock_guard<std::mutex> l(mu_);
  return stats_;
}

void Server::Log(const std::string& line) {
  if (options_.quiet) return;
  std::lock_guard<std::mutex> l(log_mu_);
  log_ << line << "\n" << std::flush;
}

io::HelloMessage Server::Hello() const {
  std::lock_guard<std::mutex> l(mu_);
  io::HelloMessage h;
  h.protocol = io::kFrameVersion;
  h.mode = ToString(pipeline_.explore.mode);
  h.scans = scans_;
  h.last_scan_id = last_id_;
  h.last_stamp_s = last_stamp_s_;
  h.resumed_scans = stats_.resumed_scans;
  h.resumed_last_scan_id = resumed_last_id_;
  h.exploration_done = last_done_;
  h.max_queue = options_.max_queue;
  h.heartbeat_interval_s = options_.heartbeat_interval_s;
  h.idle_timeout_s = options_.idle_timeout_s;
  h.max_message_bytes = options_.max_message_bytes;
  return h;
}

std::string Server::SessionStatus() const {
  if (last_done_) return "done";
  if (scans_ >= pipeline_.explore.ScanLimit(explored_area_m2_))
    return "max_scans";
  return "stopped";
}

Server::AcceptStatus Server::Accept(Scan* scan, bool assign, std::string* reason) {
  // One scan at a time from here to the commit (the network and the Velodyne threads both
  // accept): no other scan can pass the checks below before this one is committed or
  // refused, so ids stay unique and increasing, in the session and in the journal.
  std::lock_guard<std::mutex> serial(journal_mu_);
  std::string name;
  reason->clear();
  {
    std::lock_guard<std::mutex> l(mu_);
    if (queue_.size() >= static_cast<std::size_t>(options_.max_queue)) return AcceptStatus::kQueueFull;
    if (assign) {
      scan->id = ids_.empty() ? 0 : *ids_.rbegin() + 1;
      if (last_stamp_s_ && scan->stamp_s < *last_stamp_s_) scan->stamp_s = *last_stamp_s_;
    }
    name = "scan " + std::to_string(scan->id);
    if (finish_requested_) {
      *reason = name + ": the session is finishing";
    } else if (last_done_) {
      *reason = name + ": exploration is done and the session finished (send bye)";
    } else if (ids_.count(scan->id)) {
      *reason = "duplicate scan id " + std::to_string(scan->id) + ": already in the session";
    } else if (last_id_ && scan->id < *last_id_) {
      *reason = name + ": id is lower than the last accepted scan's (" +
                std::to_string(*last_id_) + "): ids must increase";
    } else if (last_stamp_s_ && scan->stamp_s < *last_stamp_s_) {
      std::ostringstream os;
      os.precision(17);
      os << name << ": stamp_s " << scan->stamp_s << " is older than the last accepted scan's ("
         << "scan " << *last_id_ << ", stamp_s " << *last_stamp_s_ << ")";
      *reason = os.str();
    } else if (const std::string bad = Explorer::CheckScanNear(*scan, pipeline_, map_box_);
               !bad.empty()) {
      *reason = bad;  // validated before it is journaled: a bad scan is never acknowledged
    } else if (const int limit = pipeline_.explore.ScanLimit(explored_area_m2_);
               scans_ >= limit) {
      *reason = name + ": the session has reached its limit of " + std::to_string(limit) +
                " scans (explore.max_scans" +
                (pipeline_.explore.max_scans > 0 ? std::string(")") : " 0: 200 + auto_scans_per_m2 per m^2 explored)");
    }
    if (!reason->empty()) {
      ++stats_.refused;
      return AcceptStatus::kRefused;
    }
  }
  // The disk, without mu_: the pipeline, the outbox, Hello() and stats() go on meanwhile.
  // The checks still hold at the commit: what they read changes only under journal_mu_
  // (held here), and the queue only shrinks. Only last_done_ may turn true meanwhile (the
  // pipeline finished the scan that ended the exploration); this scan is then one accepted
  // while that scan was in the pipeline, answered "not processed" like any such scan.
  if (options_.test_hook) options_.test_hook("journal", scan->id);
  try {
    journal_->Append(*scan);  // encoded, written and synced: on disk before the ack
  } catch (const io::JournalError& e) {
    *reason = name + ": not journaled: " + e.what();
    std::lock_guard<std::mutex> l(mu_);
    ++stats_.refused;
    return AcceptStatus::kRefused;
  }
  {
    std::lock_guard<std::mutex> l(mu_);
    ids_.insert(scan->id);
    last_id_ = scan->id;
    last_stamp_s_ = scan->stamp_s;
    ++scans_;
    ++stats_.accepted;
    queue_.push_back(*scan);
    stats_.queue_high_water =
        std::max(stats_.queue_high_water, static_cast<int>(queue_.size()));
  }
  cv_.notify_all();
  return AcceptStatus::kAccepted;
}

void Server::ProcessOne(const Scan& scan, bool replay) {
  const Pose2 robot = RobotPoseOf(scan.T_world_sensor);
  if (!path_.empty()) path_length_m_ += (robot.xy() - path_.back()).norm();
  path_.push_back(robot.xy());
  const Decision d = session_->Process(scan, robot);
  session_->Settle(d, robot, replay ? "sent (replayed from the journal)" : "sent", path_);
  const Eigen::AlignedBox2d map_box = session_->explorer().MapBox();
  const bool done = d.kind == Decision::Kind::kExplorationDone;
  bool newly_done = false;
  {
    std::lock_guard<std::mutex> l(mu_);
    newly_done = done && !last_done_;
    last_done_ = done;
    map_box_ = map_box;
    explored_area_m2_ = d.explored_area_m2;
    if (!replay) {
      ++stats_.processed;
      outbox_.push_back(io::EncodeFrame(io::MessageType::kDecision,
                                        io::EncodeDecision(io::ToMessage(d))));
    }
  }
  cv_.notify_all();
  Log((replay ? "[resumed] " : "") +
      session_->ProgressLine(d, pipeline_.explore.max_scans, -1.0, 0));
  // Exploration done ends the session: the report and the exports are written now, so
  // that they exist even if the driver never says bye; later scans are refused.
  if (newly_done) FinishSession(/*final=*/false);
}

void Server::PipelineLoop() {
  for (;;) {
    Scan scan;
    {
      std::unique_lock<std::mutex> l(mu_);
      cv_.wait(l, [&] { return !queue_.empty() || finish_requested_; });
      if (queue_.empty()) break;  // finish requested and everything queued is processed
      scan = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
    }
    cv_.notify_all();
    if (options_.test_hook) options_.test_hook("process", scan.id);
    bool after_done = false;
    {
      std::lock_guard<std::mutex> l(mu_);
      after_done = session_finished_;
      if (after_done) {
        // Accepted before the exploration_done decision of an earlier scan: the session
        // has ended, and the answer says so.
        io::DecisionMessage m;
        m.scan_id = scan.id;
        m.mode = ToString(pipeline_.explore.mode);
        m.note = "not processed: exploration was done before this scan";
        outbox_.push_back(io::EncodeFrame(io::MessageType::kDecision, io::EncodeDecision(m)));
        ++stats_.not_processed_after_done;
      }
    }
    if (!after_done && options_.pipeline_delay_ms > 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(options_.pipeline_delay_ms));
    try {
      if (!after_done) ProcessOne(scan, /*replay=*/false);
    } catch (const std::exception& e) {
      // The scan stays journaled; the session goes on with the next one.
      const std::string what = "scan " + std::to_string(scan.id) + ": pipeline error: " + e.what();
      Log(what);
      std::lock_guard<std::mutex> l(mu_);
      ++stats_.pipeline_errors;
      outbox_.push_back(io::EncodeFrame(io::MessageType::kError, what));
    }
    if (options_.test_hook) options_.test_hook("processed", scan.id);
    {
      std::lock_guard<std::mutex> l(mu_);
      busy_ = false;
    }
    cv_.notify_all();
  }
  FinishSession(/*final=*/true);
}

void Server::FinishSession(bool final) {
  std::string status;
  bool already = false;
  {
    std::lock_guard<std::mutex> l(mu_);
    status = SessionStatus();
    already = session_finished_;
    session_finished_ = true;
  }
  // Session::Finish is once per session (it releases the scan store).
  if (!already) {
    try {
      session_->Finish(status, path_length_m_);
      session_->report().wall_time_s = SecondsSince(start_);
      session_->WriteReport();
      Log("session finished: " + status + ", " + std::to_string(session_->report().scans) +
          " scans, report " + (fs::path(options_.out_dir) / "report.json").string());
    } catch (const std::exception& e) {
      Log(std::string("finishing the session failed: ") + e.what());
      status = "error: " + std::string(e.what());
    }
  }
  std::lock_guard<std::mutex> l(mu_);
  if (!already) finish_status_ = status;
  if (final) {
    finished_ = true;
    cv_.notify_all();
  }
}

void Server::VelodyneLoop() {
  while (!stop_ && !finishing_) {
    Cloud::Ptr cloud;
    io::IoStatus received = io::IoStatus::kTimeout;
    try {
      received = velodyne_->Receive(&cloud, 100);
    } catch (const std::exception& e) {
      Log(std::string("velodyne: ") + e.what());
      continue;
    }
    const int64_t packets = velodyne_->stats().packets;
    std::optional<io::PoseMessage> pose;
    {
      std::lock_guard<std::mutex> l(mu_);
      // Updated after every Receive, before the scan it returned is handled: a count past
      // the packet that completed a scan says that scan has been taken or skipped.
      stats_.velodyne_packets = packets;
      if (received != io::IoStatus::kOk || !cloud) continue;
      if (!velodyne_pose_ || velodyne_skip_one_) {
        // No pose for it, or it may have begun before the robot stopped at the pose.
        velodyne_skip_one_ = false;
        ++stats_.velodyne_skipped;
        continue;
      }
      pose = velodyne_pose_;
      velodyne_pose_.reset();
    }
    Scan scan;
    scan.points_sensor = cloud;
    scan.T_world_sensor = io::ToTransform(*pose);
    scan.stamp_s = std::chrono::duration<double>(
                       std::chrono::system_clock::now().time_since_epoch())
                       .count();
    std::string reason;
    AcceptStatus st;
    // UDP cannot be pushed back on: this thread waits for room in the queue (the kernel
    // drops the packets meanwhile; they belong to revolutions no one asked for).
    while ((st = Accept(&scan, /*assign=*/true, &reason)) == AcceptStatus::kQueueFull &&
           !stop_ && !finishing_) {
      std::unique_lock<std::mutex> l(mu_);
      cv_.wait_for(l, std::chrono::milliseconds(kPollMs));
    }
    if (st == AcceptStatus::kAccepted) {
      {
        std::lock_guard<std::mutex> l(mu_);
        ++stats_.velodyne_scans;
      }
      Log("velodyne scan " + std::to_string(scan.id) + ": " + std::to_string(cloud->size()) +
          " points at (" + std::to_string(pose->x_m) + ", " + std::to_string(pose->y_m) + ")");
    } else if (st == AcceptStatus::kRefused) {
      Log("velodyne scan refused: " + reason);
    }
  }
}

bool Server::FlushOutbox(io::TcpConnection* connection) {
  if (!connection->is_open()) return false;
  for (;;) {
    std::string frame;
    {
      std::lock_guard<std::mutex> l(mu_);
      if (outbox_.empty()) return true;
      frame = outbox_.front();
    }
    // A frame cut by a failed write is sent whole to the next driver.
    if (connection->WriteAll(frame, Ms(options_.write_timeout_s)) != io::IoStatus::kOk) {
      Log("driver " + connection->peer() + " is gone or takes no bytes: closing");
      connection->Close();
      return false;
    }
    std::lock_guard<std::mutex> l(mu_);
    outbox_.pop_front();
    stats_.decisions_sent +=
        static_cast<io::MessageType>(frame[5]) == io::MessageType::kDecision;
  }
}

Server::ConnectionEnd Server::Serve(io::TcpConnection* connection) {
  {
    std::lock_guard<std::mutex> l(mu_);
    ++stats_.connections;
  }
  Log("driver connected from " + connection->peer());
  io::FrameDecoderOptions fo;
  fo.max_payload_bytes = options_.max_message_bytes;
  io::FrameDecoder decoder(fo);
  Clock::time_point last_rx = Clock::now(), last_tx = Clock::now();
  auto send = [&](io::MessageType type, const std::string& payload) {
    if (connection->WriteAll(io::EncodeFrame(type, payload), Ms(options_.write_timeout_s)) !=
        io::IoStatus::kOk)
      return false;
    last_tx = Clock::now();
    return true;
  };
  if (!send(io::MessageType::kHello, io::EncodeHello(Hello()))) return ConnectionEnd::kDisconnected;

  std::deque<io::Frame> pending;  // decoded, not yet handled: at most one read chunk's worth
  std::size_t pending_bytes = 0;
  std::optional<io::FrameDecoder::Result> failure;
  std::string chunk;
  const Clock::time_point connected = Clock::now();
  bool handshaken = false;                      // a first complete frame (with the token) came
  std::optional<Clock::time_point> frame_began;  // when the frame being received began
  std::size_t frame_bytes_so_far = 0;
  auto refuse = [&](int ServeStats::*counter, const std::string& why) {
    Log("driver " + connection->peer() + ": " + why + ": closing the connection");
    {
      std::lock_guard<std::mutex> l(mu_);
      ++(stats_.*counter);
    }
    send(io::MessageType::kError, why);
    return ConnectionEnd::kDisconnected;
  };
  for (;;) {
    if (stop_) return ConnectionEnd::kStop;
    // One driver at a time: anyone else who connects meanwhile is told so at once, rather
    // than waiting in the backlog for this driver's whole session.
    {
      io::TcpConnection extra;
      if (listener_->Accept(&extra, 0) == io::IoStatus::kOk) {
        extra.WriteAll(io::EncodeFrame(io::MessageType::kError,
                                       "busy: this server is serving another driver (" +
                                           connection->peer() + "); only one at a time"),
                       200);
        extra.Close();
        std::lock_guard<std::mutex> l(mu_);
        ++stats_.busy_refusals;
      }
    }
    if (!handshaken && SecondsSince(connected) > options_.handshake_timeout_s)
      return refuse(&ServeStats::handshake_timeouts,
                    "handshake timeout: no complete message within " +
                        std::to_string(options_.handshake_timeout_s) + " s of connecting");
    if (frame_began && options_.min_rate_bytes_s > 0 &&
        SecondsSince(*frame_began) > options_.rate_grace_s &&
        static_cast<double>(frame_bytes_so_far) / SecondsSince(*frame_began) <
            options_.min_rate_bytes_s)
      return refuse(&ServeStats::slow_clients,
                    "too slow: a message arriving at " +
                        std::to_string(static_cast<int>(frame_bytes_so_far /
                                                        SecondsSince(*frame_began))) +
                        " bytes/s, below the floor of " +
                        std::to_string(static_cast<int>(options_.min_rate_bytes_s)) + " bytes/s");
    if (!FlushOutbox(connection)) return ConnectionEnd::kDisconnected;
    if (SecondsSince(last_tx) >= options_.heartbeat_interval_s &&
        !send(io::MessageType::kHeartbeat, ""))
      return ConnectionEnd::kDisconnected;

    bool blocked = false;
    while (!pending.empty()) {
      io::Frame& f = pending.front();
      if (!handshaken) {
        // The first frame: with a token, it must be a hello that presents it.
        if (!token_.empty() && (f.type != io::MessageType::kHello ||
                                !SameToken(PresentedToken(f.payload), token_)))
          return refuse(&ServeStats::auth_failures,
                        "authentication failed: the first message must be a hello with the "
                        "line \"token: <secret>\" of --token-file");
        handshaken = true;
      }
      if (f.type == io::MessageType::kScan) {
        Scan scan;
        std::string reason;
        io::AckMessage ack;
        if (io::DecodeScan(f.payload, &scan, &reason) != io::PayloadStatus::kOk) {
          ack.scan_id = PeekScanId(f.payload);
          std::lock_guard<std::mutex> l(mu_);
          ++stats_.refused;
        } else {
          const AcceptStatus st = Accept(&scan, /*assign=*/false, &reason);
          if (st == AcceptStatus::kQueueFull) {
            blocked = true;  // backpressure: this frame waits, the socket is not read
            break;
          }
          ack.scan_id = scan.id;
        }
        ack.status = reason.empty() ? io::AckMessage::Status::kAccepted
                                    : io::AckMessage::Status::kRefused;
        ack.reason = reason;
        if (!reason.empty()) Log("refused: " + reason);
        // Decisions already made go first: a scan refused because exploration is done
        // reaches the driver after the exploration_done decision.
        if (!FlushOutbox(connection) || !send(io::MessageType::kAck, io::EncodeAck(ack)))
          return ConnectionEnd::kDisconnected;
      } else if (f.type == io::MessageType::kBye) {
        Log("driver " + connection->peer() + " says bye");
        return ConnectionEnd::kBye;
      } else if (f.type == io::MessageType::kHello) {
        Log("driver " + connection->peer() + ": " + Shorten(f.payload));
      } else if (f.type == io::MessageType::kError) {
        Log("driver " + connection->peer() + " reports an error: " + Shorten(f.payload));
      } else if (f.type == io::MessageType::kPose) {
        io::PoseMessage pose;
        std::string error;
        if (!velodyne_) {
          error = "pose: this server has no Velodyne source (--velodyne-port)";
        } else if (io::DecodePose(f.payload, &pose, &error) == io::PayloadStatus::kOk) {
          std::lock_guard<std::mutex> l(mu_);
          velodyne_pose_ = pose;
          velodyne_skip_one_ = true;
          ++stats_.velodyne_poses;
        }
        if (!error.empty() && !send(io::MessageType::kError, error))
          return ConnectionEnd::kDisconnected;
      } else if (f.type != io::MessageType::kHeartbeat) {
        if (!send(io::MessageType::kError,
                  std::string("unexpected ") + io::ToString(f.type) + " message from a driver"))
          return ConnectionEnd::kDisconnected;
      }
      pending_bytes -= f.payload.size();
      pending.pop_front();
    }
    if (blocked) {
      std::unique_lock<std::mutex> l(mu_);
      cv_.wait_for(l, std::chrono::milliseconds(kPollMs), [&] {
        return queue_.size() < static_cast<std::size_t>(options_.max_queue) || stop_;
      });
      last_rx = Clock::now();  // not reading is our choice, not the driver's silence
      if (frame_began) frame_began = Clock::now(), frame_bytes_so_far = 0;  // nor its slowness
      continue;
    }
    if (failure) {
      // The stream cannot be trusted past a framing error: say why and close.
      Log("driver " + connection->peer() + ": " + failure->message + ": closing the connection");
      {
        std::lock_guard<std::mutex> l(mu_);
        ++stats_.frame_errors;
      }
      send(io::MessageType::kError, failure->message);
      return ConnectionEnd::kDisconnected;
    }

    chunk.clear();
    const io::IoStatus st = connection->Read(&chunk, kPollMs, kReadChunkBytes);
    if (st == io::IoStatus::kTimeout) {
      if (SecondsSince(last_rx) > options_.idle_timeout_s) {
        Log("driver " + connection->peer() + " silent for " +
            std::to_string(options_.idle_timeout_s) + " s: closing the connection");
        {
          std::lock_guard<std::mutex> l(mu_);
          ++stats_.idle_timeouts;
        }
        send(io::MessageType::kError, "idle timeout: nothing received for " +
                                          std::to_string(options_.idle_timeout_s) + " s");
        return ConnectionEnd::kDisconnected;
      }
      continue;
    }
    if (st == io::IoStatus::kClosed) {
      const io::FrameDecoder::Result r = decoder.Finish();
      if (r.error == io::FrameError::kPartialFrame) {
        std::lock_guard<std::mutex> l(mu_);
        ++stats_.partial_frames;
      }
      Log("driver " + connection->peer() + " disconnected" +
          (r.ok() ? std::string() : " (" + r.message + ")"));
      return ConnectionEnd::kDisconnected;
    }
    last_rx = Clock::now();
    io::FrameDecoder::Result r = decoder.Feed(chunk);
    for (io::Frame& f : r.frames) {
      pending_bytes += f.payload.size();
      pending.push_back(std::move(f));
    }
    // The rate floor applies to a frame while it is incomplete.
    if (decoder.buffered_bytes() == 0) {
      frame_began.reset();
      frame_bytes_so_far = 0;
    } else if (!frame_began || !r.frames.empty()) {
      frame_began = Clock::now();
      frame_bytes_so_far = decoder.buffered_bytes();
    } else {
      frame_bytes_so_far += chunk.size();
    }
    {
      std::lock_guard<std::mutex> l(mu_);
      stats_.max_held_bytes =
          std::max(stats_.max_held_bytes, pending_bytes + decoder.buffered_bytes());
    }
    if (!r.ok()) {
      r.frames.clear();
      failure = std::move(r);
    }
  }
}

void Server::WaitForFinish(io::TcpConnection* connection) {
  Clock::time_point last_tx = Clock::now();
  for (;;) {
    {
      std::unique_lock<std::mutex> l(mu_);
      cv_.wait_for(l, std::chrono::milliseconds(kPollMs), [&] { return finished_; });
      if (finished_) break;
    }
    if (connection->is_open()) {
      FlushOutbox(connection);
      if (connection->is_open() && SecondsSince(last_tx) >= options_.heartbeat_interval_s) {
        if (connection->WriteAll(io::EncodeFrame(io::MessageType::kHeartbeat, ""),
                                 Ms(options_.write_timeout_s)) != io::IoStatus::kOk)
          connection->Close();
        last_tx = Clock::now();
      }
    }
  }
}

ServeResult Server::Run() {
  pipeline_thread_ = std::thread(&Server::PipelineLoop, this);
  if (velodyne_) velodyne_thread_ = std::thread(&Server::VelodyneLoop, this);
  io::TcpConnection connection;
  ConnectionEnd end = ConnectionEnd::kStop;
  while (!stop_) {
    try {
      if (listener_->Accept(&connection, kPollMs * 2) != io::IoStatus::kOk) continue;
      end = Serve(&connection);
    } catch (const std::exception& e) {
      Log(std::string("connection error: ") + e.what());
      end = ConnectionEnd::kDisconnected;
    }
    if (end != ConnectionEnd::kDisconnected) break;
    connection.Close();
    Log("waiting for the next driver");
  }
  // Bye or stop: no new scans; what is queued is processed, then the session finished.
  finishing_ = true;
  {
    // Under journal_mu_ too: no scan is then between its checks and its commit (a Velodyne
    // scan being journaled is in the queue before the pipeline can find the queue empty
    // and the finish requested), and every later one is refused.
    std::lock_guard<std::mutex> serial(journal_mu_);
    std::lock_guard<std::mutex> l(mu_);
    finish_requested_ = true;
  }
  cv_.notify_all();
  if (velodyne_thread_.joinable()) velodyne_thread_.join();
  try {
    WaitForFinish(&connection);
    if (connection.is_open() && FlushOutbox(&connection)) {
      connection.WriteAll(io::EncodeFrame(io::MessageType::kBye, ""), Ms(options_.write_timeout_s));
      connection.ShutdownWrite();
    }
  } catch (const std::exception& e) {
    Log(std::string("connection error: ") + e.what());
  }
  connection.Close();
  pipeline_thread_.join();
  ServeResult result;
  {
    std::lock_guard<std::mutex> l(mu_);
    result.status = finish_status_;
    result.stats = stats_;
  }
  result.report = session_->report();
  return result;
}

namespace {

std::atomic<bool>* g_stop_flag = nullptr;
extern "C" void OnStopSignal(int) {
  if (g_stop_flag) g_stop_flag->store(true);
}

// --velodyne-pose x,y,z,yaw_deg: metres and degrees.
io::PoseMessage ParseVelodynePose(const std::string& v) {
  std::vector<double> xs;
  std::stringstream ss(v);
  std::string part;
  const NumberRange range{-1e6, 1e6};
  while (std::getline(ss, part, ',')) {
    double x = 0.0;
    if (!ParseNumber(part, range, &x))
      throw std::invalid_argument("--velodyne-pose " + v + ": " + part +
                                  ": expected a number in " + range.ToString());
    xs.push_back(x);
  }
  if (xs.size() != 4)
    throw std::invalid_argument("--velodyne-pose " + v +
                                ": expected x,y,z,yaw_deg (metres, degrees)");
  io::PoseMessage p;
  p.x_m = xs[0];
  p.y_m = xs[1];
  p.z_m = xs[2];
  p.yaw_rad = xs[3] * M_PI / 180.0;
  return p;
}

// Serves until bye or a signal, then prints the summary; the exit code.
int Serve(const ServeOptions& o) {
  Server server(o, std::cout);
  g_stop_flag = server.StopFlag();
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  const ServeResult r = server.Run();
  g_stop_flag = nullptr;
  if (!o.quiet) {
    const ServeStats& s = r.stats;
    std::cout << "serve: " << r.status << "; " << s.accepted << " scans accepted, " << s.refused
              << " refused, " << s.resumed_scans << " resumed, " << s.connections
              << " connections, " << s.partial_frames << " partial frames discarded, "
              << s.frame_errors << " framing errors, queue high water " << s.queue_high_water
              << "/" << o.max_queue << "\n";
  }
  return r.status.rfind("error", 0) == 0 ? 1 : 0;
}

}  // namespace

int ServeMain(int argc, char** argv) {
  ServeOptions o;
  o.config_path = "configs/default.yaml";
  FlagReader f("serve",
               "Takes scans from a robot's driver over TCP: every scan is validated, appended "
               "to the journal in the run folder and synced, acknowledged and run through the "
               "pipeline; each decision goes back to the driver. A restart on the same run "
               "folder replays the journal first. SIGINT or SIGTERM finish the session "
               "cleanly.");
  f.Value("--listen", "HOST:PORT", "TCP address for the driver (port 0: any free port)",
          [&](const std::string& v) { o.listen = io::ParseEndpoint(v); })
      .Required()
      .String("--out", "DIR", "the run folder; holds the journal", &o.out_dir)
      .Required()
      .Switch("--force", "overwrite a run folder that holds files but no journal", &o.force,
              true)
      .String("--config", "PATH", "pipeline config (default configs/default.yaml)",
              &o.config_path)
      .Choice("--mode", "overrides the config's explore.mode", ExploreModeChoices(), &o.mode)
      .Int("--max-scans", "N", "overrides the config's explore.max_scans", 1, 100000,
           &o.max_scans)
      .Int("--max-queue", "N", "scans accepted but not yet processed, at most (default 4)", 1,
           10000, &o.max_queue)
      .Double("--idle-timeout-s", "S",
              "a driver that sends nothing this long is dropped; also the write timeout, and "
              "the heartbeat comes at least 3 times within it (default 10)",
              {0.1, 86400},
              [&](double s) {
                o.idle_timeout_s = s;
                o.write_timeout_s = s;
                o.heartbeat_interval_s = std::min(o.heartbeat_interval_s, s / 3);
              })
      .Double("--heartbeat-s", "S",
              "a heartbeat after this long without sending anything (default 1)",
              {0.01, 3600}, &o.heartbeat_interval_s)
      .Int("--max-message-bytes", "N", "bytes of one frame's payload, at most (default 64 MiB)",
           static_cast<long>(io::kScanPayloadHeaderBytes), 4294967295L, &o.max_message_bytes)
      .String("--token-file", "PATH",
              "a shared secret (the file's first line, >= 16 characters) that a driver's "
              "hello must present as \"token: <secret>\"", &o.token_file)
      .Switch("--insecure-listen", "allow --listen beyond loopback without --token-file",
              &o.insecure_listen, true)
      .Double("--handshake-timeout-s", "S",
              "a new connection's first message must arrive within S (default 5)", {0.01, 3600},
              &o.handshake_timeout_s)
      .Double("--min-rate-bytes-s", "B",
              "a message that has begun must arrive at B bytes/s at least, after 5 s (default "
              "1024; 0 = off)", {0, 1e12}, &o.min_rate_bytes_s)
      .Int("--velodyne-port", "P", "take scans from a Velodyne on this UDP port (0: any free port)",
           0, 65535, &o.velodyne_port)
      .String("--velodyne-host", "H", "address the Velodyne receiver binds (default 0.0.0.0)",
              &o.velodyne_host)
      .Value("--velodyne-pose", "x,y,z,yaw_deg",
             "the sensor's pose for the first Velodyne scan (metres, degrees)",
             [&](const std::string& v) { o.velodyne_pose = ParseVelodynePose(v); })
      .Int("--velodyne-revolutions", "N", "revolutions stacked into one Velodyne scan (default 1)",
           1, 100, &o.velodyne.revolutions_per_scan)
      .String("--port-file", "PATH", "the bound TCP port is written to this file", &o.port_file)
      .Switch("--no-scan-figures", "no figures/scan_NNN.svg after every scan", &o.figure_per_scan,
              false)
      .Switch("--no-models", "no model/ files (room models, dense, building)", &o.export_models,
              false)
      .Int("--pipeline-delay-ms", "N", "testing: the pipeline sleeps this long per scan", 0,
           600000, &o.pipeline_delay_ms)
      .Switch("--quiet", "no progress lines", &o.quiet);
  if (!f.Parse(argc, argv, 2)) return 0;
  if (o.velodyne_pose && !o.velodyne_port)
    throw f.Misuse("--velodyne-pose needs --velodyne-port");
  return f.Run([&] { return Serve(o); });
}

}  // namespace roomex::app

// `roomex serve`: the online session. A robot's driver connects over TCP and sends scans
// (io/frame.h, io/messages.h); every scan is validated, appended to the journal and synced
// to disk, acknowledged, and handed to the pipeline through a bounded queue; the decision
// goes back to the driver. A restart on the same run folder replays the journal first.
// The README's "Online: serve and feed" section is the protocol's reference.
//
// Threads: the caller of Run() reads and writes the TCP connection; a pipeline thread owns
// the Session; a Velodyne thread (optional) assembles UDP packets into scans. Between the
// readers and the pipeline sits a queue of at most `max_queue` scans. When it is full the
// network thread stops reading the socket, the kernel's buffers fill and the driver's
// writes block (TCP backpressure): nothing is dropped, and the server never holds more
// than one read chunk plus one frame of a driver's bytes outside the queue.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <iosfwd>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include "io/net/frame.h"
#include "io/net/journal.h"
#include "io/net/messages.h"
#include "io/report/run_folder.h"
#include "io/net/socket.h"
#include "io/drivers/velodyne.h"
#include "pipeline/explorer.h"

namespace roomex::app {

class Session;

struct ServeOptions {
  io::Endpoint listen;                  // TCP address for the driver (port 0: any free port)
  std::string out_dir;                  // the run folder; holds the journal
  std::string config_path;              // pipeline config ("" = the defaults in code)
  std::optional<ExploreMode> mode;      // overrides the config
  std::optional<int> max_scans;         // overrides the config (explore.max_scans)
  int max_queue = 4;                    // scans accepted but not yet processed, at most
  double idle_timeout_s = 10.0;         // s; a driver that sends nothing this long is dropped
  double heartbeat_interval_s = 1.0;    // s; the server sends a heartbeat after this long
                                        // without sending anything
  double write_timeout_s = 10.0;        // s; a driver that takes no bytes this long is dropped
  uint32_t max_message_bytes = io::kDefaultMaxPayloadBytes;  // bytes of one frame's payload
  std::optional<uint16_t> velodyne_port;  // UDP port of a Velodyne (0: any free port); none
                                          // when unset
  std::string velodyne_host = "0.0.0.0";  // address the Velodyne receiver binds
  std::optional<io::PoseMessage> velodyne_pose;  // the sensor's pose for the first scan
  io::RevolutionAssemblerOptions velodyne;       // how packets become scans
  bool figure_per_scan = true;          // figures/scan_NNN.svg after every scan
  bool export_models = true;            // model/ files (room models, dense, building)
  std::string port_file;                // the bound TCP port is written here ("" = none)
  int pipeline_delay_ms = 0;            // ms; testing: the pipeline sleeps this long per scan
  // Testing: called for scan `scan_id` at `point`: "journal" just before Accept appends
  // the scan to the journal (under journal_mu_ only: a slow disk can be played here),
  // "process" before the pipeline takes it up and "processed" once its decision is in
  // the outbox (no lock of the server held), "replay" before a journaled scan is replayed
  // at start-up (a throw there plays a failed restart). Empty: none.
  std::function<void(const char* point, int scan_id)> test_hook;
  bool quiet = false;                   // no progress lines
  // A run folder with files but no journal is refused unless forced (then emptied); one
  // with a journal is resumed from it.
  bool force = false;
  // Hostile or broken clients. A new connection must send its first complete frame within
  // handshake_timeout_s; a frame that has begun must keep arriving at min_rate_bytes_s
  // (after a grace of rate_grace_s), so one byte a second cannot hold the server; while a
  // driver is served, other connections get an `error` ("busy") and are closed at once.
  double handshake_timeout_s = 5.0;
  double min_rate_bytes_s = 1024.0;
  double rate_grace_s = 5.0;
  // A shared secret (the file's first line, at least 16 characters): a driver's first
  // frame must be a hello with a line "token: <secret>". Without one, --listen must be a
  // loopback address unless insecure_listen.
  std::string token_file;
  bool insecure_listen = false;
  void Validate() const;                // throws std::invalid_argument naming the field
};

struct ServeStats {
  int resumed_scans = 0;        // replayed from the journal at start-up
  int accepted = 0;             // scans journaled and acknowledged in this run
  int refused = 0;              // scans refused (duplicate id, older stamp, bad payload, ...)
  int processed = 0;            // scans through the pipeline in this run (resumed excluded)
  int not_processed_after_done = 0;  // accepted while the exploration_done scan was in the
                                     // pipeline: answered exploration_done, not processed
  int decisions_sent = 0;       // decision messages written to a driver
  int connections = 0;          // drivers accepted
  int partial_frames = 0;       // connections that ended inside a frame (bytes discarded)
  int frame_errors = 0;         // connections closed for a framing error (CRC, size, ...)
  int idle_timeouts = 0;        // connections closed because the driver fell silent
  int handshake_timeouts = 0;   // connections that sent no complete frame in time
  int slow_clients = 0;         // connections closed for a frame arriving below the rate floor
  int busy_refusals = 0;        // connections refused while another driver was served
  int auth_failures = 0;        // connections closed for a missing or wrong token
  int queue_high_water = 0;     // most scans ever waiting in the queue
  std::size_t max_held_bytes = 0;  // most driver bytes held outside the queue
  int velodyne_scans = 0;       // Velodyne scans taken into the session
  int velodyne_poses = 0;       // pose messages taken from drivers
  int velodyne_skipped = 0;     // assembled Velodyne scans not taken (no pose request)
  int64_t velodyne_packets = 0;  // UDP payloads the Velodyne receiver took from its socket
  int pipeline_errors = 0;      // scans the pipeline threw on (logged, session goes on)
};

struct ServeResult {
  std::string status;  // the report's status: done, max_scans or stopped
  ServeStats stats;
  io::RunReport report;
};

class Server {
 public:
  // Loads the config, recovers the journal in `out_dir` and replays every journaled scan
  // through a fresh Session (the run folder is regenerated from it), then listens. Throws
  // std::invalid_argument for bad options, io::ConfigError for a bad config,
  // io::JournalError for a corrupt journal, io::SocketError when it cannot listen.
  Server(const ServeOptions& options, std::ostream& log);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  uint16_t port() const { return listener_->port(); }
  uint16_t velodyne_port() const;  // 0 without a Velodyne source

  // Serves drivers, one connection at a time, until a driver says bye or Stop() is
  // called; then processes what is queued, finishes the session (exports, report.json)
  // and returns. Call once.
  ServeResult Run();
  // Ends Run() cleanly; safe from any thread (not from a signal handler: see StopFlag()).
  void Stop() { stop_ = true; }
  // The flag Stop() sets, for a signal handler to set directly.
  std::atomic<bool>* StopFlag() { return &stop_; }

  ServeStats stats() const;

 private:
  // A fresh Session, and every journaled scan replayed through it.
  void ReplayJournal(const io::JournalRecovery& recovered);
  enum class AcceptStatus { kAccepted, kQueueFull, kRefused };
  enum class ConnectionEnd { kDisconnected, kBye, kStop };

  void Log(const std::string& line);
  // Validates, journals and enqueues one scan. kQueueFull: nothing done. Under journal_mu_
  // throughout; mu_ only for the checks and for the commit, not while the scan is
  // encoded, written and synced. `assign` (Velodyne scans): the scan gets the next id and
  // a stamp no older than the last.
  AcceptStatus Accept(Scan* scan, bool assign, std::string* reason);
  // Writes the outbox to `connection`; false when the driver has gone or stopped reading.
  bool FlushOutbox(io::TcpConnection* connection);
  // Waits until the pipeline has finished the session, keeping `connection` (when open)
  // served with decisions and heartbeats.
  void WaitForFinish(io::TcpConnection* connection);
  ConnectionEnd Serve(io::TcpConnection* connection);
  void PipelineLoop();
  void VelodyneLoop();
  void ProcessOne(const Scan& scan, bool replay);
  // Session::Finish + WriteReport, once; `final`: the pipeline thread is done (Run
  // may return).
  void FinishSession(bool final);
  io::HelloMessage Hello() const;
  std::string SessionStatus() const;  // done, max_scans or stopped

  ServeOptions options_;
  std::ostream& log_;
  std::mutex log_mu_;
  PipelineOptions pipeline_;
  std::unique_ptr<Session> session_;
  std::unique_ptr<io::RunFolderLock> lock_;  // the run folder, for the server's lifetime
  std::string token_;                         // from token_file; empty = none
  Eigen::AlignedBox2d map_box_;               // the map's extent after the last scan (mu_)
  double explored_area_m2_ = 0.0;             // explored after the last scan (mu_)
  std::unique_ptr<io::Journal> journal_;
  std::unique_ptr<io::TcpListener> listener_;
  std::unique_ptr<io::VelodyneUdpReceiver> velodyne_;

  std::atomic<bool> stop_{false};
  std::atomic<bool> finishing_{false};  // no new scans: the session is being finished
  // Serializes Accept: the checks, the journal append and the commit of one scan are one
  // step with respect to any other scan (network and Velodyne threads), so two scans
  // cannot both pass the duplicate-id check and the journal holds them in id order. It
  // guards journal_; ids_, last_id_, last_stamp_s_, scans_, pushes to queue_ and
  // finish_requested_ change only under both it and mu_ (reading them takes either).
  // Lock order: journal_mu_, then mu_; mu_ is never held while waiting for journal_mu_.
  std::mutex journal_mu_;
  mutable std::mutex mu_;  // everything below
  std::condition_variable cv_;
  std::deque<Scan> queue_;
  std::deque<std::string> outbox_;  // encoded frames for the driver (decisions, errors)
  std::set<int> ids_;               // every accepted scan id
  std::optional<int> last_id_;
  std::optional<double> last_stamp_s_;
  std::optional<int> resumed_last_id_;
  int scans_ = 0;                   // accepted, resumed included
  bool busy_ = false;               // the pipeline holds a scan
  bool last_done_ = false;          // the last decision was exploration_done
  bool finish_requested_ = false;
  bool session_finished_ = false;   // Session::Finish was called
  bool finished_ = false;           // and the pipeline thread is done
  std::string finish_status_;
  std::optional<io::PoseMessage> velodyne_pose_;  // pose for the next Velodyne scan
  bool velodyne_skip_one_ = false;  // the next assembled scan may have begun before the pose
  ServeStats stats_;
  std::vector<Vec2> path_;          // scan positions, for the figures and the path length
  double path_length_m_ = 0.0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();

  std::thread pipeline_thread_;
  std::thread velodyne_thread_;
};

// `roomex serve ...`: parses the command line (argv[1] == "serve"), serves, returns the
// exit code. SIGINT and SIGTERM finish the session cleanly.
int ServeMain(int argc, char** argv);

}  // namespace roomex::app

#include "apps/feed.h"

#include <cctype>
#include <fstream>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include "apps/flags.h"

namespace roomex::app {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kPollMs = 20;  // ms; how long one read waits

int Ms(double seconds) { return static_cast<int>(std::lround(seconds * 1000.0)); }
double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Where each scan of the sequence stands.
enum class State {
  kUnsent,
  kSent,       // written, no ack yet
  kAcked,      // journaled by the server, decision pending
  kAnswered,   // decision received
  kRefused,    // the server refused it (final)
  kInSession,  // the server already had it when we (re)connected (final)
  kAfterDone,  // after the exploration_done decision: a driver stops there (final)
};
bool Final(State s) {
  return s == State::kAnswered || s == State::kRefused || s == State::kInSession ||
         s == State::kAfterDone;
}

std::string DecisionLine(const io::DecisionMessage& d) {
  std::ostringstream os;
  os << "[scan " << std::setw(4) << d.scan_id << "] " << std::fixed << std::setprecision(1)
     << "explored " << std::setw(6) << d.explored_area_m2 << " m^2  ";
  if (d.room >= 0) os << "room " << d.room << "  ";
  for (int r : d.rooms_detected) os << "[room " << r << " detected] ";
  for (int r : d.rooms_done) os << "[room " << r << " done] ";
  if (d.has_goal)
    os << d.planner << " goal (" << std::setprecision(2) << d.goal_x_m << ", " << d.goal_y_m
       << ", yaw " << d.goal_yaw_rad << " rad)";
  else
    os << d.decision;
  if (!d.note.empty()) os << "  (" << d.note << ")";
  return os.str();
}

// One connection's worth of the feed; returns false when the connection was lost.
class FeedConnection {
 public:
  explicit FeedConnection(const FeedOptions& o) : o_(o) {}

  // Connects, retrying until connect_timeout_s; false (with `error`) when it cannot.
  bool Open(std::string* error) {
    const Clock::time_point t0 = Clock::now();
    for (;;) {
      try {
        conn_ = io::TcpConnection::Connect(o_.to, 1000);
        break;
      } catch (const io::SocketError& e) {
        if (SecondsSince(t0) > o_.connect_timeout_s) {
          *error = e.what();
          return false;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    }
    io::FrameDecoderOptions fo;
    fo.max_payload_bytes = o_.max_message_bytes;
    decoder_ = io::FrameDecoder(fo);
    last_rx_ = last_tx_ = Clock::now();
    return true;
  }

  // Reads what has arrived (waiting up to `timeout_ms`) into `frames`. False when the
  // connection is lost, the stream is damaged, or the server fell silent.
  bool Poll(int timeout_ms, std::vector<io::Frame>* frames, std::string* why) {
    frames->clear();
    if (SecondsSince(last_tx_) >= o_.heartbeat_interval_s &&
        !Send(io::MessageType::kHeartbeat, "")) {
      *why = "the server takes no bytes";
      return false;
    }
    std::string chunk;
    const io::IoStatus st = conn_.Read(&chunk, timeout_ms);
    if (st == io::IoStatus::kClosed) {
      *why = "the server closed the connection";
      return false;
    }
    if (st == io::IoStatus::kTimeout) {
      if (SecondsSince(last_rx_) > o_.idle_timeout_s) {
        *why = "the server was silent for " + std::to_string(o_.idle_timeout_s) + " s";
        return false;
      }
      return true;
    }
    last_rx_ = Clock::now();
    io::FrameDecoder::Result r = decoder_.Feed(chunk);
    *frames = std::move(r.frames);
    if (!r.ok()) {
      *why = "damaged stream from the server: " + r.message;
      return false;
    }
    return true;
  }

  bool Send(io::MessageType type, const std::string& payload) {
    if (conn_.WriteAll(io::EncodeFrame(type, payload), Ms(o_.idle_timeout_s)) != io::IoStatus::kOk)
      return false;
    last_tx_ = Clock::now();
    return true;
  }
  bool SendRaw(const std::string& frame) {
    if (conn_.WriteAll(frame, Ms(o_.idle_timeout_s)) != io::IoStatus::kOk) return false;
    last_tx_ = Clock::now();
    return true;
  }
  void Close() { conn_.Close(); }

 private:
  const FeedOptions& o_;
  io::TcpConnection conn_;
  io::FrameDecoder decoder_;
  Clock::time_point last_rx_, last_tx_;
};

}  // namespace

void FeedOptions::Validate() const {
  if (dir.empty()) throw std::invalid_argument("FeedOptions.dir: empty");
  if (!(rate_hz >= 0.0 && rate_hz <= 10000.0))
    throw std::invalid_argument("FeedOptions.rate_hz: must be in [0, 10000]");
  if (window < 1 || window > 1000) throw std::invalid_argument("FeedOptions.window: must be in [1, 1000]");
  if (!(connect_timeout_s >= 0.0)) throw std::invalid_argument("FeedOptions.connect_timeout_s: negative");
  if (!(idle_timeout_s > 0.0)) throw std::invalid_argument("FeedOptions.idle_timeout_s: must be positive");
  if (!(heartbeat_interval_s > 0.0 && heartbeat_interval_s < idle_timeout_s))
    throw std::invalid_argument(
        "FeedOptions.heartbeat_interval_s: must be positive and below idle_timeout_s");
  if (!(finish_timeout_s > 0.0)) throw std::invalid_argument("FeedOptions.finish_timeout_s: must be positive");
  if (max_reconnects < 0) throw std::invalid_argument("FeedOptions.max_reconnects: negative");
  sequence.Validate();
}

FeedResult RunFeed(const FeedOptions& o, std::ostream& out) {
  o.Validate();
  // The server's secret goes in the hello, on a line of its own.
  std::string token_line;
  if (!o.token_file.empty()) {
    std::ifstream in(o.token_file);
    std::string token;
    if (!in || !std::getline(in, token))
      throw std::runtime_error(o.token_file + ": cannot read the token");
    while (!token.empty() && std::isspace(static_cast<unsigned char>(token.back()))) token.pop_back();
    token_line = "\ntoken: " + token;
  }
  io::SequenceReader reader(o.dir, o.sequence);
  FeedResult result;
  const std::size_t n = reader.size();
  result.scans = static_cast<int>(n);
  std::vector<State> state(n, State::kUnsent);
  std::map<int, std::size_t> index_of;
  for (std::size_t i = 0; i < n; ++i) index_of[reader.ids()[i]] = i;
  if (!o.quiet)
    out << "roomex feed: " << n << " scans from " << reader.scan_dir() << " (poses: "
        << reader.pose_note() << ") to " << o.to.ToString() << "\n" << std::flush;

  const auto in_flight = [&] {
    int k = 0;
    for (State s : state) k += s == State::kSent || s == State::kAcked;
    return k;
  };
  const auto all_final = [&] {
    for (State s : state)
      if (!Final(s)) return false;
    return true;
  };
  // The scan whose decision was exploration_done: nothing after it is sent.
  std::optional<int> done_id;
  const auto after_done = [&](std::size_t i) {
    if (!done_id || reader.ids()[i] <= *done_id || Final(state[i])) return false;
    state[i] = State::kAfterDone;
    ++result.after_done;
    return true;
  };
  // Handles one frame from the server; false on bye (the server ended the session).
  const auto handle = [&](const io::Frame& f) {
    std::string error;
    if (f.type == io::MessageType::kAck) {
      io::AckMessage ack;
      if (io::DecodeAck(f.payload, &ack, &error) != io::PayloadStatus::kOk) {
        out << "feed: bad ack from the server: " << error << "\n";
        return true;
      }
      const auto it = index_of.find(ack.scan_id);
      if (ack.status == io::AckMessage::Status::kRefused && it != index_of.end() &&
          after_done(it->second)) {
        // Sent before the exploration_done decision came back: refused, as expected.
      } else if (ack.status == io::AckMessage::Status::kRefused) {
        ++result.refused;
        result.refusals.push_back(ack);
        out << "feed: scan " << ack.scan_id << " refused: " << ack.reason << "\n";
        if (it != index_of.end() && !Final(state[it->second])) state[it->second] = State::kRefused;
      } else if (it != index_of.end() && state[it->second] == State::kSent) {
        ++result.accepted;
        state[it->second] = State::kAcked;
      }
    } else if (f.type == io::MessageType::kDecision) {
      io::DecisionMessage d;
      if (io::DecodeDecision(f.payload, &d, &error) != io::PayloadStatus::kOk) {
        out << "feed: bad decision from the server: " << error << "\n";
        return true;
      }
      result.decisions.push_back(d);
      const auto it = index_of.find(d.scan_id);
      if (it != index_of.end() && !Final(state[it->second])) {
        // A decision whose ack was lost with a connection also acknowledges the scan.
        if (state[it->second] == State::kSent) ++result.accepted;
        state[it->second] = State::kAnswered;
        ++result.answered;
        if (d.decision == "exploration_done" && (!done_id || d.scan_id < *done_id)) {
          done_id = d.scan_id;
          for (std::size_t i = 0; i < n; ++i)
            if (state[i] == State::kUnsent) after_done(i);
        }
      }
      if (!o.quiet) out << DecisionLine(d) << "\n" << std::flush;
    } else if (f.type == io::MessageType::kError) {
      out << "feed: server error: " << f.payload << "\n";
    } else if (f.type == io::MessageType::kBye) {
      return false;
    }
    return true;
  };

  Clock::time_point last_send = Clock::now() - std::chrono::hours(1);
  int lost = 0;
  for (;;) {
    FeedConnection c(o);
    std::string why;
    if (!c.Open(&why)) {
      result.error = "cannot connect to " + o.to.ToString() + ": " + why;
      return result;
    }
    // The server speaks first: its hello says which scans it already has.
    std::vector<io::Frame> frames;
    std::optional<io::HelloMessage> hello;
    const Clock::time_point t0 = Clock::now();
    bool alive = true;
    while (!hello && alive) {
      alive = c.Poll(kPollMs, &frames, &why);
      for (const io::Frame& f : frames) {
        if (f.type == io::MessageType::kHello && !hello) {
          io::HelloMessage h;
          std::string error;
          if (io::DecodeHello(f.payload, &h, &error) != io::PayloadStatus::kOk) {
            result.error = "bad hello from the server: " + error;
            return result;
          }
          hello = h;
        } else {
          handle(f);
        }
      }
      if (!hello && SecondsSince(t0) > o.idle_timeout_s) {
        why = "no hello from the server";
        alive = false;
      }
    }
    if (hello) {
      for (std::size_t i = 0; i < n; ++i) {
        if (Final(state[i])) continue;
        const int id = reader.ids()[i];
        if (hello->resumed_last_scan_id && id <= *hello->resumed_last_scan_id) {
          // Replayed from the journal at the server's start: its decision is not sent again.
          state[i] = State::kInSession;
          ++result.already_in_session;
        } else if (hello->last_scan_id && id <= *hello->last_scan_id) {
          // Journaled in this server's life: its decision comes (again) if ours was in
          // flight; a scan we never sent was given by an earlier driver.
          if (state[i] == State::kUnsent) {
            state[i] = State::kInSession;
            ++result.already_in_session;
          } else if (state[i] == State::kSent) {
            state[i] = State::kAcked;
            ++result.accepted;
          }
        } else {
          state[i] = State::kUnsent;  // not journaled: (re)send
        }
      }
      if (hello->exploration_done) {
        // The session ended with its last scan: the rest is not sent.
        done_id = hello->last_scan_id.value_or(std::numeric_limits<int>::min());
        for (std::size_t i = 0; i < n; ++i) after_done(i);
      }
      if (!o.quiet && (hello->scans > 0 || lost > 0))
        out << "feed: the server has " << hello->scans << " scans (" << hello->resumed_scans
            << " resumed from its journal)\n";
      alive = c.Send(io::MessageType::kHello, "roomex feed " + o.dir + token_line);
    }
    while (alive) {
      if (all_final()) {
        if (!o.say_bye) return result;
        // Bye: the server processes what it holds, finishes the session and answers bye.
        if (!c.Send(io::MessageType::kBye, "")) {
          why = "the server takes no bytes";
          break;
        }
        const Clock::time_point t_bye = Clock::now();
        while (SecondsSince(t_bye) < o.finish_timeout_s) {
          if (!c.Poll(kPollMs * 5, &frames, &why)) break;
          for (const io::Frame& f : frames)
            if (!handle(f)) {
              result.finished = true;
              c.Close();
              return result;
            }
        }
        result.error = "the server did not answer bye: " + (why.empty() ? "timeout" : why);
        return result;
      }
      std::size_t next = 0;
      while (next < n && state[next] != State::kUnsent) ++next;
      const bool rate_ok = o.rate_hz <= 0.0 || SecondsSince(last_send) >= 1.0 / o.rate_hz;
      if (next < n && in_flight() < o.window && rate_ok) {
        io::SequenceScan s = reader.Read(next);
        if (!c.SendRaw(io::EncodeFrame(io::MessageType::kScan, io::EncodeScan(s.scan)))) {
          why = "the server takes no bytes";
          break;
        }
        state[next] = State::kSent;
        last_send = Clock::now();
        continue;
      }
      if (!c.Poll(kPollMs, &frames, &why)) break;
      bool bye = false;
      for (const io::Frame& f : frames) bye = bye || !handle(f);
      if (bye) {
        why = "the server said bye";
        break;
      }
    }
    c.Close();
    ++lost;
    ++result.reconnects;
    out << "feed: connection lost (" << why << ")";
    if (lost > o.max_reconnects) {
      out << "\n";
      result.error = "connection lost " + std::to_string(lost) + " times, last: " + why;
      return result;
    }
    out << ": reconnecting\n" << std::flush;
    for (State& s : state)
      if (s == State::kSent) s = State::kUnsent;  // never acknowledged: the hello decides
  }
}

namespace {
// Feeds, prints the summary; the exit code.
int Feed(const FeedOptions& o) {
  const FeedResult r = RunFeed(o, std::cout);
  std::cout << "feed: " << r.scans << " scans, " << r.accepted << " accepted, " << r.refused
            << " refused, " << r.answered << " answered, " << r.already_in_session
            << " already in the session, " << r.after_done << " after exploration done, "
            << r.reconnects << " reconnects"
            << (r.finished ? ", the server finished the session" : "") << "\n";
  if (!r.error.empty()) {
    std::cerr << "roomex feed: error: " << r.error << "\n";
    return 1;
  }
  return r.ok() ? 0 : 3;
}

}  // namespace

int FeedMain(int argc, char** argv) {
  FeedOptions o;
  FlagReader f("feed",
               "The reference driver: streams a recorded sequence to `roomex serve` as a "
               "robot's driver would, prints every decision, reconnects when the connection "
               "drops (or the server is restarted) and resends only what the server lacks. "
               "Exit code 0 when every scan was answered, 3 when some were refused, 1 when the "
               "feed gave up.");
  f.Positional("DIR", "the recorded sequence", &o.dir)
      .Value("--to", "HOST:PORT", "the server",
             [&](const std::string& v) { o.to = io::ParseEndpoint(v); })
      .Required()
      .Choice("--pose-source", "where the poses come from (default auto)", PoseSourceChoices(),
              &o.sequence.pose_source)
      .String("--pose-file", "PATH", "KITTI or TUM pose file (default: looked for beside the scans)",
              &o.sequence.pose_file)
      .Double("--rate-hz", "R", "scans per second at most (default 0: as the server answers)",
              {0, 10000}, &o.rate_hz)
      .Int("--window", "N", "scans sent but not yet answered, at most (default 2)", 1, 1000,
           &o.window)
      .Double("--connect-timeout-s", "S", "how long each (re)connection keeps trying (default 10)",
              {0, 86400}, &o.connect_timeout_s)
      .String("--token-file", "PATH", "the server's shared secret (its --token-file)",
              &o.token_file)
      .Double("--idle-timeout-s", "S",
              "a server silent this long is taken as gone; the heartbeat comes at least 3 "
              "times within it (default 30)",
              {0.1, 86400},
              [&](double s) {
                o.idle_timeout_s = s;
                o.heartbeat_interval_s = std::min(o.heartbeat_interval_s, s / 3);
              })
      .Switch("--no-bye", "do not end with bye (the server does not finish the session)",
              &o.say_bye, false)
      .Switch("--quiet", "no line per decision", &o.quiet);
  if (!f.Parse(argc, argv, 2)) return 0;
  return f.Run([&] { return Feed(o); });
}

}  // namespace roomex::app

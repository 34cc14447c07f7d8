#include "apps/feed.h"

#include <gtest/gtest.h>

#include <future>
#include <nlohmann/json.hpp>
#include <set>

#include "apps/serve.h"
#include "io/net/journal.h"
#include "tests/apps/serve_test_util.h"

namespace roomex::app {
namespace {

using namespace serve_testing;  // NOLINT: the helpers of these tests
const std::string kBinary = ROOMEX_BINARY;

nlohmann::json ReadJson(const std::string& path) { return nlohmann::json::parse(std::ifstream(path)); }

// The "scan" of every line of a decisions.jsonl, in order.
std::vector<int> DecisionScans(const std::string& path) {
  std::vector<int> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) out.push_back(nlohmann::json::parse(line).at("scan").get<int>());
  return out;
}

TEST(FeedTest, StreamsAnExplorationToServeAndGetsTheSameDecisionsAndRunFolder) {
  const std::string sequence = TwoRoomsSequence();
  // As many scans as the exploration that recorded the sequence took.
  const nlohmann::json explored = ReadJson(sequence + "/report.json");
  const int n = explored["scans"].get<int>();
  ASSERT_GE(n, 3);
  ServeOptions so;
  so.listen = io::Endpoint{"127.0.0.1", 0};
  so.out_dir = TempPath("feed_served");
  fs::remove_all(so.out_dir);
  so.config_path = ReplayConfig();
  so.quiet = true;
  std::ostringstream server_log;
  Server server(so, server_log);
  std::future<ServeResult> served = std::async(std::launch::async, [&] { return server.Run(); });

  FeedOptions fo;
  fo.dir = sequence;
  fo.to = io::Endpoint{"127.0.0.1", server.port()};
  std::ostringstream out;
  const FeedResult r = RunFeed(fo, out);
  const ServeResult s = served.get();
  EXPECT_TRUE(r.ok()) << r.error << "\n" << out.str();
  EXPECT_EQ(r.scans, n);
  EXPECT_EQ(r.accepted, n);
  EXPECT_EQ(r.answered, n);
  EXPECT_EQ(r.refused, 0);
  EXPECT_TRUE(r.finished);
  EXPECT_NE(out.str().find("[scan    " + std::to_string(n - 1) + "]"), std::string::npos) << out.str();

  // The server ran the same pipeline on the same scans as `explore`: the same goals,
  // the same end, the same rooms.
  const nlohmann::json report = ReadJson(so.out_dir + "/report.json");
  EXPECT_EQ(s.status, "done");
  EXPECT_EQ(report["status"], "done");
  EXPECT_EQ(report["scans"], n);
  EXPECT_EQ(report["rooms"].size(), explored["rooms"].size());
  ASSERT_EQ(r.decisions.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(r.decisions.back().decision, "exploration_done");
  std::ifstream explore_decisions(sequence + "/decisions.jsonl");
  std::string line;
  std::vector<nlohmann::json> goals;
  while (std::getline(explore_decisions, line)) goals.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(goals.size(), static_cast<std::size_t>(n));  // two_rooms has no unreachable goal
  for (std::size_t i = 0; i + 1 < goals.size(); ++i) {
    ASSERT_TRUE(r.decisions[i].has_goal);
    EXPECT_NEAR(r.decisions[i].goal_x_m, goals[i]["goal"]["x_m"].get<double>(), 1e-9);
    EXPECT_NEAR(r.decisions[i].goal_y_m, goals[i]["goal"]["y_m"].get<double>(), 1e-9);
  }
  // The run folder of a served session is that of explore: scans, poses, decisions,
  // figures, models.
  EXPECT_EQ(CountLines(so.out_dir + "/scans/poses.txt"), n);
  std::vector<int> ids(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) ids[static_cast<std::size_t>(i)] = i;
  EXPECT_EQ(DecisionScans(so.out_dir + "/decisions.jsonl"), ids);
  EXPECT_TRUE(fs::exists(so.out_dir + "/figures/final.svg"));
  EXPECT_TRUE(fs::exists(so.out_dir + "/model/dense.ply"));
  EXPECT_TRUE(fs::exists(so.out_dir + "/" + std::string(io::kJournalFileName)));
}

TEST(FeedTest, AnUnreachableServerIsAnErrorNotAHang) {
  FeedOptions fo;
  fo.dir = TwoRoomsSequence();
  // A port nobody listens on: bind one, learn it, close it.
  uint16_t port = 0;
  { port = io::TcpListener(io::Endpoint{"127.0.0.1", 0}).port(); }
  fo.to = io::Endpoint{"127.0.0.1", port};
  fo.connect_timeout_s = 0.5;
  std::ostringstream out;
  const FeedResult r = RunFeed(fo, out);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error.find("cannot connect"), std::string::npos) << r.error;
}

std::vector<std::string> ServeArgs(const std::string& out_dir, const std::string& port_file,
                                   const std::string& listen = "127.0.0.1:0",
                                   int pipeline_delay_ms = 300) {
  return {kBinary,    "serve",         "--listen", listen,
          "--out",    out_dir,         "--port-file", port_file,
          "--config", ReplayConfig(), "--max-queue", "2",
          "--pipeline-delay-ms", std::to_string(pipeline_delay_ms), "--no-scan-figures"};
}

// THE test of the journal: the server is killed (SIGKILL, no chance to clean up) in the
// middle of a session with acknowledged scans still queued, restarted on the same run
// folder, and has every scan it acknowledged.
TEST(FeedTest, KillDashNineLosesNoAcknowledgedScan) {
  constexpr int kScans = 10;
  const std::vector<Scan> scans = CycledScans(kScans);
  const std::string sequence = WriteSequence(scans, "kill_sequence");
  const std::string dir = TempPath("kill_run");
  fs::remove_all(dir);
  const std::string log = TempPath("kill_serve.log");
  fs::remove(log);

  std::set<int> acked;
  {
    const std::string port_file = TempPath("kill_port_1");
    fs::remove(port_file);
    // A pipeline of a second per scan: when the fifth ack arrives, at most two scans
    // are processed and the others wait in the queue.
    const pid_t pid = Spawn(ServeArgs(dir, port_file, "127.0.0.1:0", 1000), log);
    const ChildGuard guard(pid);
    ASSERT_GT(pid, 0);
    const uint16_t port = WaitForPortFile(port_file, pid, 60.0);
    ASSERT_NE(port, 0) << Slurp(log);
    RawDriver d(port);
    EXPECT_EQ(d.hello().scans, 0);
    // The driver sends everything at once; the slow pipeline and the queue of 2 hold the
    // acks back, so the kill finds acknowledged scans that were never processed.
    std::thread writer([&] {
      for (const Scan& s : scans)
        if (!d.Send(ScanFrame(s))) break;  // the server is gone
    });
    while (acked.size() < 5) {
      const io::AckMessage a = d.Ack(60.0);
      if (a.scan_id == -999) break;
      ASSERT_EQ(a.status, io::AckMessage::Status::kAccepted) << a.reason;
      acked.insert(a.scan_id);
    }
    ASSERT_EQ(kill(pid, SIGKILL), 0);
    EXPECT_EQ(WaitExit(pid, 30.0), -1);  // killed by the signal
    writer.join();  // its writes fail once the server is gone
    d.connection().Close();
    ASSERT_EQ(acked.size(), 5u);
    EXPECT_LT(static_cast<int>(d.decisions_.size()), 5) << "every acked scan was processed";
  }
  // The journal on disk holds every acknowledged scan (a torn tail at most).
  const io::JournalRecovery j = io::RecoverJournal((fs::path(dir) / io::kJournalFileName).string());
  EXPECT_NE(j.status, io::JournalRecovery::Status::kCorrupt) << j.message;
  std::set<int> journaled;
  for (const Scan& s : j.scans) journaled.insert(s.id);
  for (int id : acked) EXPECT_TRUE(journaled.count(id)) << "scan " << id << " lost";

  // Restart on the same folder: the journal is replayed before the server listens.
  const std::string port_file = TempPath("kill_port_2");
  fs::remove(port_file);
  const pid_t pid = Spawn(ServeArgs(dir, port_file), log);
  const ChildGuard guard(pid);
  ASSERT_GT(pid, 0);
  const uint16_t port = WaitForPortFile(port_file, pid, 60.0);
  ASSERT_NE(port, 0) << Slurp(log);
  {
    RawDriver query(port);
    const io::HelloMessage& h = query.hello();
    EXPECT_EQ(h.resumed_scans, static_cast<int>(j.scans.size()));
    EXPECT_EQ(h.scans, h.resumed_scans);
    ASSERT_TRUE(h.resumed_last_scan_id.has_value());
    EXPECT_GE(*h.resumed_last_scan_id, *acked.rbegin());
  }
  // Every acknowledged scan is in the restarted session's run folder already.
  for (int id : acked) {
    char name[32];
    std::snprintf(name, sizeof(name), "scan_%06d.pcd", id);
    EXPECT_TRUE(fs::exists(fs::path(dir) / "scans" / name)) << name;
  }
  // `roomex feed` sends the rest (the server tells it what it has) and says bye.
  const std::string feed_log = TempPath("kill_feed.log");
  fs::remove(feed_log);
  const pid_t feed = Spawn({kBinary, "feed", sequence, "--to", "127.0.0.1:" + std::to_string(port)},
                           feed_log);
  const ChildGuard feed_guard(feed);
  EXPECT_EQ(WaitExit(feed, 120.0), 0) << Slurp(feed_log);
  EXPECT_EQ(WaitExit(pid, 120.0), 0) << Slurp(log);
  EXPECT_NE(Slurp(feed_log).find(std::to_string(j.scans.size()) + " already in the session"),
            std::string::npos)
      << Slurp(feed_log);

  const nlohmann::json report = ReadJson(dir + "/report.json");
  EXPECT_EQ(report["scans"], kScans);
  std::vector<int> all(kScans);
  for (int i = 0; i < kScans; ++i) all[i] = i;
  EXPECT_EQ(DecisionScans(dir + "/decisions.jsonl"), all);
  EXPECT_EQ(CountLines(dir + "/scans/poses.txt"), kScans);
  EXPECT_NE(Slurp(log).find("resumed " + std::to_string(j.scans.size()) + " scans"),
            std::string::npos);
}

TEST(FeedTest, FeedReconnectsToARestartedServerAndFinishes) {
  constexpr int kScans = 8;
  const std::string sequence = WriteSequence(CycledScans(kScans), "reconnect_sequence");
  const std::string dir = TempPath("reconnect_run");
  fs::remove_all(dir);
  const std::string log = TempPath("reconnect_serve.log");
  const std::string feed_log = TempPath("reconnect_feed.log");
  fs::remove(log);
  fs::remove(feed_log);
  const std::string port_file = TempPath("reconnect_port");
  fs::remove(port_file);
  pid_t server = Spawn(ServeArgs(dir, port_file), log);
  const ChildGuard guard(server);
  const uint16_t port = WaitForPortFile(port_file, server, 60.0);
  ASSERT_NE(port, 0) << Slurp(log);
  const std::string to = "127.0.0.1:" + std::to_string(port);
  const pid_t feed = Spawn({kBinary, "feed", sequence, "--to", to, "--window", "3"}, feed_log);
  const ChildGuard feed_guard(feed);
  // Kill the server once the feed has printed two decisions.
  const Clock::time_point t0 = Clock::now();
  auto decisions_printed = [&] {
    const std::string text = Slurp(feed_log);
    int n = 0;
    for (std::size_t at = text.find("[scan "); at != std::string::npos; at = text.find("[scan ", at + 1)) ++n;
    return n;
  };
  while (decisions_printed() < 2 && SecondsSince(t0) < 60.0)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_GE(decisions_printed(), 2) << Slurp(feed_log);
  kill(server, SIGKILL);
  EXPECT_EQ(WaitExit(server, 30.0), -1);
  // Same port: the feed reconnects to where it was talking.
  server = Spawn(ServeArgs(dir, port_file, to), log);
  const ChildGuard restarted_guard(server);
  EXPECT_EQ(WaitExit(feed, 120.0), 0) << Slurp(feed_log);
  EXPECT_EQ(WaitExit(server, 120.0), 0) << Slurp(log);
  EXPECT_NE(Slurp(feed_log).find("reconnecting"), std::string::npos) << Slurp(feed_log);
  const nlohmann::json report = ReadJson(dir + "/report.json");
  EXPECT_EQ(report["scans"], kScans);
  std::vector<int> all(kScans);
  for (int i = 0; i < kScans; ++i) all[i] = i;
  EXPECT_EQ(DecisionScans(dir + "/decisions.jsonl"), all);
}

TEST(FeedTest, SigtermFinishesTheSessionCleanly) {
  const std::vector<Scan> scans = CycledScans(2);
  const std::string dir = TempPath("sigterm_run");
  fs::remove_all(dir);
  const std::string log = TempPath("sigterm_serve.log");
  fs::remove(log);
  const std::string port_file = TempPath("sigterm_port");
  fs::remove(port_file);
  const pid_t pid = Spawn(ServeArgs(dir, port_file), log);
  const ChildGuard guard(pid);
  const uint16_t port = WaitForPortFile(port_file, pid, 60.0);
  ASSERT_NE(port, 0) << Slurp(log);
  RawDriver d(port);
  for (const Scan& s : scans) {
    ASSERT_TRUE(d.Send(ScanFrame(s)));
    EXPECT_EQ(d.Ack().status, io::AckMessage::Status::kAccepted);
  }
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  // The queued scans are processed, the session finished, the driver told.
  EXPECT_TRUE(d.NextOf(io::MessageType::kBye, 60.0).has_value());
  EXPECT_EQ(WaitExit(pid, 60.0), 0) << Slurp(log);
  EXPECT_EQ(d.decisions_.size(), 2u);
  const nlohmann::json report = ReadJson(dir + "/report.json");
  EXPECT_EQ(report["scans"], 2);
  EXPECT_EQ(report["status"], "stopped");
}

TEST(FeedTest, MisusedCommandLinesExitWithTwoAndSayWhy) {
  const std::string log = TempPath("misuse.log");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{kBinary, "serve", "--listen", "127.0.0.1:0"}, "--out DIR is required"},
      {{kBinary, "serve", "--listen", "127.0.0.1:0", "--out", TempPath("misuse_run"),
        "--max-queue", "0"},
       "--max-queue 0: expected a whole number in [1, 10000]"},
      {{kBinary, "serve", "--listen", "nowhere", "--out", TempPath("misuse_run")},
       "expected HOST:PORT"},
      {{kBinary, "serve", "--listen", "127.0.0.1:0", "--out", TempPath("misuse_run"),
        "--velodyne-port", "0", "--velodyne-pose", "1,2,3"},
       "expected x,y,z,yaw_deg"},
      {{kBinary, "feed", TwoRoomsSequence()}, "--to HOST:PORT is required"},
      {{kBinary, "feed", TwoRoomsSequence(), "--to", "127.0.0.1:1", "--rate-hz", "fast"},
       "--rate-hz fast: expected a number"},
  };
  for (const auto& [args, message] : cases) {
    fs::remove(log);
    const pid_t pid = Spawn(args, log);
    const ChildGuard guard(pid);
    EXPECT_EQ(WaitExit(pid, 60.0), 2) << args[1] << ": " << Slurp(log);
    EXPECT_NE(Slurp(log).find(message), std::string::npos) << Slurp(log);
  }
}

}  // namespace
}  // namespace roomex::app

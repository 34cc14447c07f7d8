#include "apps/serve.h"

#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <future>
#include <mutex>
#include <nlohmann/json.hpp>

#include "io/net/journal.h"
#include "io/drivers/pcap.h"
#include "tests/apps/serve_test_util.h"
#include "tests/io/drivers/velodyne_room.h"

namespace roomex::app {
namespace {

using namespace serve_testing;  // NOLINT: the helpers of these tests

// A server in a thread of the test, on an ephemeral loopback port.
class RunningServer {
 public:
  RunningServer(const ServeOptions& options) : server_(options, log_) {
    result_ = std::async(std::launch::async, [this] { return server_.Run(); });
  }
  ~RunningServer() {
    if (result_.valid()) {
      server_.Stop();
      result_.wait();
    }
  }
  Server& server() { return server_; }
  uint16_t port() { return server_.port(); }
  ServeResult Join() { return result_.get(); }
  ServeResult StopAndJoin() {
    server_.Stop();
    return result_.get();
  }
  // Waits until `pred(stats)` holds (false after `timeout_s`).
  template <typename Pred>
  bool WaitFor(Pred pred, double timeout_s = 60.0) {
    const Clock::time_point t0 = Clock::now();
    while (SecondsSince(t0) < timeout_s) {
      if (pred(server_.stats())) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  std::string log() const { return log_.str(); }

 private:
  std::ostringstream log_;
  Server server_;
  std::future<ServeResult> result_;
};

ServeOptions Options(const std::string& name) {
  ServeOptions o;
  o.listen = io::Endpoint{"127.0.0.1", 0};
  o.out_dir = TempPath(name);
  fs::remove_all(o.out_dir);
  o.config_path = ReplayConfig();
  o.mode = ExploreMode::k2d;
  o.figure_per_scan = false;
  o.export_models = false;
  return o;
}

TEST(ServeTest, RefusesDuplicatesOlderStampsAndBadFramesAndTheSessionGoesOn) {
  std::vector<Scan> scans = CycledScans(5);
  RunningServer s(Options("serve_refusals"));
  std::vector<io::DecisionMessage> decisions;
  {
    RawDriver a(s.port());
    EXPECT_EQ(a.hello().scans, 0);
    EXPECT_FALSE(a.hello().last_scan_id.has_value());
    ASSERT_TRUE(a.Send(ScanFrame(scans[0])));
    io::AckMessage ack = a.Ack();
    EXPECT_EQ(ack.scan_id, 0);
    EXPECT_EQ(ack.status, io::AckMessage::Status::kAccepted) << ack.reason;

    // The same id again.
    ASSERT_TRUE(a.Send(ScanFrame(scans[0])));
    ack = a.Ack();
    EXPECT_EQ(ack.status, io::AckMessage::Status::kRefused);
    EXPECT_NE(ack.reason.find("duplicate scan id 0"), std::string::npos) << ack.reason;

    // A new id with a stamp older than scan 0's.
    Scan older = scans[1];
    older.stamp_s = -1.0;
    ASSERT_TRUE(a.Send(ScanFrame(older)));
    ack = a.Ack();
    EXPECT_EQ(ack.status, io::AckMessage::Status::kRefused);
    EXPECT_NE(ack.reason.find("older than the last accepted"), std::string::npos) << ack.reason;

    // A payload whose point count disagrees with its size: refused, named by its id.
    std::string bad = io::EncodeScan(scans[2]);
    bad.resize(bad.size() - 12);
    ASSERT_TRUE(a.Send(io::EncodeFrame(io::MessageType::kScan, bad)));
    ack = a.Ack();
    EXPECT_EQ(ack.scan_id, 2);
    EXPECT_EQ(ack.status, io::AckMessage::Status::kRefused);
    EXPECT_NE(ack.reason.find("payload bytes"), std::string::npos) << ack.reason;

    // The session goes on.
    ASSERT_TRUE(a.Send(ScanFrame(scans[3])));
    ack = a.Ack();
    EXPECT_EQ(ack.scan_id, 3);
    EXPECT_EQ(ack.status, io::AckMessage::Status::kAccepted) << ack.reason;

    while (a.decisions_.size() < 2 && a.NextOf(io::MessageType::kDecision, 60.0)) {
    }
    ASSERT_EQ(a.decisions_.size(), 2u);
    // A damaged frame: the stream cannot be trusted, the server says why and closes.
    std::string damaged = ScanFrame(scans[4]);
    damaged[damaged.size() / 2] ^= 0x40;
    ASSERT_TRUE(a.Send(damaged));
    EXPECT_TRUE(a.UntilClosed(30.0));
    ASSERT_FALSE(a.errors_.empty());
    EXPECT_NE(a.errors_.back().find("CRC"), std::string::npos) << a.errors_.back();
    decisions.insert(decisions.end(), a.decisions_.begin(), a.decisions_.end());
  }
  {
    // A reconnecting driver finds the session where it was; 4 GB announced is refused
    // after the 16-byte header, before anything is allocated.
    RawDriver b(s.port());
    EXPECT_EQ(b.hello().scans, 2);
    EXPECT_EQ(b.hello().last_scan_id, std::optional<int>(3));
    EXPECT_EQ(b.hello().resumed_scans, 0);
    std::string header = io::EncodeFrame(io::MessageType::kScan, "").substr(0, 16);
    for (int i = 8; i < 12; ++i) header[i] = '\xff';
    ASSERT_TRUE(b.Send(header));
    EXPECT_TRUE(b.UntilClosed(30.0));
    ASSERT_FALSE(b.errors_.empty());
    EXPECT_NE(b.errors_.back().find("4294967295"), std::string::npos) << b.errors_.back();
    decisions.insert(decisions.end(), b.decisions_.begin(), b.decisions_.end());
  }
  {
    // Half a frame, then the driver goes away: the bytes are discarded and counted.
    RawDriver c(s.port());
    const std::string frame = ScanFrame(scans[4]);
    ASSERT_TRUE(c.Send(frame.substr(0, frame.size() / 2)));
    c.connection().Close();
  }
  ASSERT_TRUE(s.WaitFor([](const ServeStats& st) { return st.partial_frames == 1; }))
      << s.log();
  {
    // The driver reconnects and sends the scan whole.
    RawDriver d(s.port());
    EXPECT_EQ(d.hello().scans, 2);
    ASSERT_TRUE(d.Send(ScanFrame(scans[4])));
    const io::AckMessage ack = d.Ack();
    EXPECT_EQ(ack.scan_id, 4);
    EXPECT_EQ(ack.status, io::AckMessage::Status::kAccepted) << ack.reason;
    // Every accepted scan is answered, whichever connection the decision went out on.
    while (decisions.size() + d.decisions_.size() < 3 && d.NextOf(io::MessageType::kDecision, 60.0)) {
    }
    ASSERT_TRUE(d.Send(io::EncodeFrame(io::MessageType::kBye, "")));
    EXPECT_TRUE(d.NextOf(io::MessageType::kBye, 60.0).has_value());
    decisions.insert(decisions.end(), d.decisions_.begin(), d.decisions_.end());
  }
  const ServeResult r = s.Join();
  std::vector<int> answered;
  for (const io::DecisionMessage& m : decisions) answered.push_back(m.scan_id);
  EXPECT_EQ(answered, (std::vector<int>{0, 3, 4}));
  EXPECT_EQ(r.stats.accepted, 3);
  EXPECT_EQ(r.stats.refused, 3);
  EXPECT_EQ(r.stats.frame_errors, 2);
  EXPECT_EQ(r.stats.partial_frames, 1);
  EXPECT_EQ(r.stats.connections, 4);
  EXPECT_EQ(r.report.scans, 3);
  // Only accepted scans are journaled.
  const io::JournalRecovery j =
      io::RecoverJournal((fs::path(TempPath("serve_refusals")) / io::kJournalFileName).string());
  ASSERT_EQ(j.scans.size(), 3u);
  EXPECT_EQ(j.scans[2].id, 4);
}

TEST(ServeTest, AFastDriverMeetsBackpressureAndEveryScanIsAnswered) {
  constexpr int kScans = 12;
  const std::vector<Scan> scans = CycledScans(kScans);
  ServeOptions o = Options("serve_backpressure");
  o.max_queue = 2;
  o.pipeline_delay_ms = 100;  // a pipeline slower than the driver
  // The pipeline starts on scan 0 only once the queue behind it is full, so the queue
  // surely reaches its bound (whatever the disk's speed against the pipeline's).
  std::atomic<Server*> server{nullptr};
  std::atomic<bool> queue_filled{false};
  o.test_hook = [&](const char* point, int id) {
    if (std::string(point) != "process" || id != 0) return;
    const Clock::time_point t0 = Clock::now();
    while (!queue_filled && SecondsSince(t0) < 60.0) {
      const Server* p = server.load();
      if (p && p->stats().queue_high_water >= 2) queue_filled = true;
      else std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  };
  RunningServer s(o);
  server = &s.server();
  RawDriver d(s.port());
  std::size_t frame_bytes = 0;
  for (const Scan& scan : scans) frame_bytes = std::max(frame_bytes, ScanFrame(scan).size());
  // The driver writes every scan as fast as the socket takes them, without waiting for
  // answers; the test reads the answers at the same time.
  std::thread writer([&] {
    for (const Scan& scan : scans) ASSERT_TRUE(d.Send(ScanFrame(scan)));
  });
  while (static_cast<int>(d.decisions_.size()) < kScans &&
         d.NextOf(io::MessageType::kDecision, 120.0)) {
  }
  writer.join();
  ASSERT_TRUE(d.Send(io::EncodeFrame(io::MessageType::kBye, "")));
  EXPECT_TRUE(d.NextOf(io::MessageType::kBye, 60.0).has_value());
  const ServeResult r = s.Join();

  ASSERT_EQ(d.acks_.size(), static_cast<std::size_t>(kScans));
  for (int i = 0; i < kScans; ++i) {
    EXPECT_EQ(d.acks_[i].scan_id, i);
    EXPECT_EQ(d.acks_[i].status, io::AckMessage::Status::kAccepted) << d.acks_[i].reason;
  }
  ASSERT_EQ(d.decisions_.size(), static_cast<std::size_t>(kScans));
  for (int i = 0; i < kScans; ++i) EXPECT_EQ(d.decisions_[i].scan_id, i);
  // The queue filled up to its bound and never beyond it.
  EXPECT_TRUE(queue_filled);
  EXPECT_EQ(r.stats.queue_high_water, 2);
  // What the server held of the driver's bytes outside the queue stayed within one
  // frame and one read chunk, though the driver sent kScans frames at once: the rest
  // waited in the kernel's buffers and in the driver's blocked writes.
  EXPECT_GT(r.stats.max_held_bytes, 0u);
  EXPECT_LE(r.stats.max_held_bytes, frame_bytes + 64 * 1024);
  EXPECT_LT(r.stats.max_held_bytes * 4, frame_bytes * kScans);
  EXPECT_EQ(r.report.scans, kScans);
}

TEST(ServeTest, ThePipelineGoesOnWhileAScanIsBeingJournaled) {
  // The journal append of scan 1 is held, as on a slow disk, until the pipeline has
  // processed scan 0 and put its decision in the outbox; and the pipeline starts on scan
  // 0 only once that append has begun. So scan 0 goes through the pipeline entirely while
  // scan 1 is being journaled. A server that journaled under the lock the pipeline needs
  // could not get there: the held append would give up after its deadline, and the test
  // fail. Nothing here depends on timing; the deadlines only end a broken run.
  struct Gate {
    std::mutex mu;
    std::condition_variable cv;
    bool journaling_1 = false;    // the append of scan 1 has begun
    bool processed_0 = false;     // scan 0's decision is in the outbox
    bool append_gave_up = false;  // the append of scan 1 waited for scan 0 in vain
    bool process_gave_up = false;
  } gate;
  ServeOptions o = Options("serve_journal_not_blocking");
  o.test_hook = [&gate](const char* point, int id) {
    const std::string p = point;
    std::unique_lock<std::mutex> l(gate.mu);
    if (p == "journal" && id == 1) {
      gate.journaling_1 = true;
      gate.cv.notify_all();
      gate.append_gave_up =
          !gate.cv.wait_for(l, std::chrono::seconds(60), [&] { return gate.processed_0; });
    } else if (p == "process" && id == 0) {
      gate.process_gave_up =
          !gate.cv.wait_for(l, std::chrono::seconds(60), [&] { return gate.journaling_1; });
    } else if (p == "processed" && id == 0) {
      gate.processed_0 = true;
      gate.cv.notify_all();
    }
  };
  const std::vector<Scan> scans = CycledScans(2);
  RunningServer s(o);
  RawDriver d(s.port());
  ASSERT_TRUE(d.Send(ScanFrame(scans[0])));
  io::AckMessage ack = d.Ack(120.0);
  EXPECT_EQ(ack.scan_id, 0);
  EXPECT_EQ(ack.status, io::AckMessage::Status::kAccepted) << ack.reason;
  ASSERT_TRUE(d.Send(ScanFrame(scans[1])));
  ack = d.Ack(120.0);
  EXPECT_EQ(ack.scan_id, 1);
  EXPECT_EQ(ack.status, io::AckMessage::Status::kAccepted) << ack.reason;
  // Scan 0's decision was made while scan 1 was being journaled, so it came before
  // scan 1's ack.
  ASSERT_GE(d.decisions_.size(), 1u) << s.log();
  EXPECT_EQ(d.decisions_[0].scan_id, 0);
  while (d.decisions_.size() < 2 && d.NextOf(io::MessageType::kDecision, 60.0)) {
  }
  ASSERT_TRUE(d.Send(io::EncodeFrame(io::MessageType::kBye, "")));
  EXPECT_TRUE(d.NextOf(io::MessageType::kBye, 60.0).has_value());
  const ServeResult r = s.Join();
  {
    std::lock_guard<std::mutex> l(gate.mu);
    EXPECT_TRUE(gate.processed_0);
    EXPECT_FALSE(gate.append_gave_up)
        << "the pipeline did not finish scan 0 while scan 1 was being journaled";
    EXPECT_FALSE(gate.process_gave_up);
  }
  ASSERT_EQ(d.decisions_.size(), 2u);
  EXPECT_EQ(d.decisions_[1].scan_id, 1);
  EXPECT_EQ(r.stats.accepted, 2);
  EXPECT_EQ(r.stats.processed, 2);
  // Both are journaled, in order.
  const io::JournalRecovery j = io::RecoverJournal(
      (fs::path(TempPath("serve_journal_not_blocking")) / io::kJournalFileName).string());
  ASSERT_EQ(j.scans.size(), 2u);
  EXPECT_EQ(j.scans[0].id, 0);
  EXPECT_EQ(j.scans[1].id, 1);
}

TEST(ServeTest, ASilentDriverIsDroppedAndAHeartbeatingOneIsNot) {
  // Margins, not races. The heartbeating driver is never quiet for more than about 0.1 s,
  // 30 times less than the timeout, and it stays connected for 1.5 timeouts, so a server
  // that did not count its heartbeats would have dropped it. The silent driver is
  // dropped, and not before the timeout: the test's clock starts before it connects, so
  // before the server's clock for it. How soon after the timeout the drop comes is not
  // asserted (a loaded machine may be late).
  constexpr double kIdleS = 3.0;
  ServeOptions o = Options("serve_idle");
  o.idle_timeout_s = kIdleS;
  o.heartbeat_interval_s = 0.1;
  RunningServer s(o);
  {
    RawDriver alive(s.port());
    std::vector<std::string> unexpected;  // any frame but a heartbeat (an idle-timeout error)
    double longest_quiet_s = 0.0;         // the longest the driver went without sending
    const Clock::time_point t0 = Clock::now();
    Clock::time_point last_send = t0;
    while (SecondsSince(t0) < 1.5 * kIdleS && !alive.closed_) {
      longest_quiet_s = std::max(longest_quiet_s, SecondsSince(last_send));
      ASSERT_TRUE(alive.Send(io::EncodeFrame(io::MessageType::kHeartbeat, "")));
      last_send = Clock::now();
      if (const std::optional<io::Frame> f = alive.Next(0.1))
        unexpected.push_back(std::string(io::ToString(f->type)) + ": " + f->payload);
    }
    EXPECT_FALSE(alive.closed_) << "longest quiet " << longest_quiet_s << " s\n" << s.log();
    EXPECT_TRUE(unexpected.empty()) << unexpected.front();
    EXPECT_GT(alive.heartbeats_, 0);  // the server's
    EXPECT_EQ(s.server().stats().idle_timeouts, 0);
  }
  {
    const Clock::time_point t0 = Clock::now();
    RawDriver silent(s.port());
    EXPECT_TRUE(silent.UntilClosed(60.0)) << s.log();
    const double closed_after_s = SecondsSince(t0);
    ASSERT_FALSE(silent.errors_.empty());
    EXPECT_NE(silent.errors_.back().find("idle timeout"), std::string::npos)
        << silent.errors_.back();
    EXPECT_GE(closed_after_s, kIdleS);
  }
  const ServeResult r = s.StopAndJoin();
  EXPECT_EQ(r.stats.idle_timeouts, 1);
  EXPECT_EQ(r.status, "stopped");
}

// A capture of a VLP-16 standing in the synthetic box room: `revolutions` turns.
std::string WriteRoomPcap(const std::string& name, int revolutions) {
  namespace sv = io::synthetic_velodyne;
  const std::string path = TempPath(name);
  io::PcapWriter w(path);
  // 0.4 deg per block: 900 blocks = 75 packets per revolution.
  const std::vector<std::string> packets =
      sv::RoomPackets(io::VelodyneModel::kVlp16, 0, 40, 75 * revolutions + 2);
  double t = 1.0;
  for (const std::string& p : packets) w.Write(t += 0.0013, sv::Udp(io::kVelodyneDataPort, p));
  w.Close();
  return path;
}

// Sends the data-port packets of the capture at `path` to the server's Velodyne port at
// most kWindow at a time: a window goes out only once the server has taken every packet
// before it (ServeStats::velodyne_packets). A window is far below what a socket's
// receive buffer holds (32 packets take about 75 KB of kernel memory; the smallest
// default buffer is 208 KiB, and the receiver asks for more), so the kernel drops none
// however slowly the receiver runs (a journal sync, a loaded machine), and what the
// server makes of the packets does not depend on timing, as it does for a burst. Returns
// the number sent; fails the test when the server has not taken them all at the end.
int64_t ReplayInWindows(RunningServer& s, const std::string& path, const io::Endpoint& to) {
  constexpr int64_t kWindow = 32;
  const int64_t before = s.server().stats().velodyne_packets;
  int64_t sent = 0;
  bool taken = true;
  auto all_taken = [&] {
    return s.WaitFor([&](const ServeStats& st) { return st.velodyne_packets >= before + sent; });
  };
  io::PcapReader reader(path);
  io::UdpSocket socket = io::UdpSocket::ForSending();
  io::PcapPacket packet;
  while (reader.Next(&packet) == io::PcapReader::Status::kPacket) {
    io::UdpDatagram udp;
    if (io::ParseUdpPacket(packet.data, reader.link_type(), &udp) != io::UdpParseStatus::kOk ||
        udp.dst_port != io::kVelodyneDataPort)
      continue;
    if (sent > 0 && sent % kWindow == 0 && !(taken = all_taken())) break;
    socket.SendTo(to, udp.payload);
    ++sent;
  }
  if (taken) taken = all_taken();
  EXPECT_TRUE(taken) << "the server took " << s.server().stats().velodyne_packets - before
                           << " of " << sent << " packets\n" << s.log();
  return sent;
}

TEST(ServeTest, VelodynePacketsOverUdpBecomeScansAtTheGivenPoses) {
  ServeOptions o = Options("serve_velodyne");
  // 16 beams 2 deg apart: the default band of +-5 cm at the sensor's height would catch
  // the walls only within 3 m; +-30 cm sees the whole box.
  o.config_path = TempPath("serve_velodyne.yaml");
  std::ofstream(o.config_path) << "slice:\n  half_band_m: 0.3\n";
  o.velodyne_port = 0;
  o.velodyne_host = "127.0.0.1";
  io::PoseMessage pose;
  pose.x_m = 0.5;
  pose.y_m = -0.5;
  pose.z_m = 1.0;  // the box's floor is 1 m below the sensor
  o.velodyne_pose = pose;
  RunningServer s(o);
  ASSERT_NE(s.server().velodyne_port(), 0);
  const io::Endpoint to{"127.0.0.1", s.server().velodyne_port()};
  const std::string pcap = WriteRoomPcap("serve_room.pcap", 3);
  constexpr int64_t kPackets = 75 * 3 + 2;
  // Three revolutions, every packet taken (paced, see ReplayInWindows): the first at the
  // given pose is scan 0, the next two have no pose and are skipped.
  EXPECT_EQ(ReplayInWindows(s, pcap, to), kPackets);
  ASSERT_TRUE(s.WaitFor([](const ServeStats& st) { return st.processed == 1; })) << s.log();
  {
    const ServeStats st = s.server().stats();
    EXPECT_EQ(st.velodyne_packets, kPackets);
    EXPECT_EQ(st.velodyne_scans, 1);
    EXPECT_EQ(st.velodyne_skipped, 2);
  }

  // A driver moves the robot and asks for the next scan there; the first revolution
  // assembled after the request may have begun before it and is skipped.
  RawDriver d(s.port());
  pose.x_m = 1.0;
  pose.y_m = 0.25;
  pose.yaw_rad = 0.5;
  ASSERT_TRUE(d.Send(io::EncodeFrame(io::MessageType::kPose, io::EncodePose(pose))));
  ASSERT_TRUE(s.WaitFor([](const ServeStats& st) { return st.velodyne_poses == 1; }));
  // Three more revolutions: skipped (it may have begun before the pose), scan 1, no pose.
  EXPECT_EQ(ReplayInWindows(s, pcap, to), kPackets);
  // The decision of the first scan waited for a driver; the second's follows.
  while ((d.decisions_.empty() || d.decisions_.back().scan_id != 1) &&
         d.NextOf(io::MessageType::kDecision, 60.0)) {
  }
  ASSERT_EQ(d.decisions_.size(), 2u) << s.log();
  EXPECT_EQ(d.decisions_[0].scan_id, 0);
  EXPECT_EQ(d.decisions_[1].scan_id, 1);
  ASSERT_TRUE(d.Send(io::EncodeFrame(io::MessageType::kBye, "")));
  EXPECT_TRUE(d.NextOf(io::MessageType::kBye, 60.0).has_value());
  const ServeResult r = s.Join();
  EXPECT_EQ(r.stats.velodyne_packets, 2 * kPackets);
  EXPECT_EQ(r.stats.velodyne_scans, 2);
  EXPECT_EQ(r.stats.velodyne_skipped, 4);
  EXPECT_EQ(r.report.scans, 2);
  EXPECT_GT(r.report.explored_area_m2, 10.0);  // of the 8 m x 6 m box

  // Both scans are in the run folder at their poses, a whole revolution each.
  io::SequenceReader back(o.out_dir);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_NEAR((back.poses()[0].translation() - Eigen::Vector3d(0.5, -0.5, 1.0)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((back.poses()[1].translation() - Eigen::Vector3d(1.0, 0.25, 1.0)).norm(), 0.0, 1e-6);
  const Eigen::Matrix3d R = back.poses()[1].rotation();
  EXPECT_NEAR(std::atan2(R(1, 0), R(0, 0)), 0.5, 1e-6);
  // 900 blocks x 32 firings per revolution, less the open window of 25 blocks: no packet
  // of either revolution was lost.
  EXPECT_EQ(back.Read(0).scan.points_sensor->size(), 900u * 32 - 25 * 32);
  EXPECT_EQ(back.Read(1).scan.points_sensor->size(), 900u * 32 - 25 * 32);
}

TEST(ServeTest, ARealVelodyneCaptureReplayedOverUdpIsProcessed) {
  const char* dir = std::getenv("ROOMEX_LIDAR_DIR");
  if (!dir || !fs::is_directory(dir))
    GTEST_SKIP() << "set ROOMEX_LIDAR_DIR to a folder of Velodyne .pcap files";
  int tried = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".pcap") continue;
    ++tried;
    SCOPED_TRACE(e.path().string());
    ServeOptions o = Options("serve_real_" + e.path().stem().string());
    o.velodyne_port = 0;
    o.velodyne_host = "127.0.0.1";
    o.velodyne_pose = io::PoseMessage{0.0, 0.0, 1.0, 0.0};
    RunningServer s(o);
    const int64_t sent = io::ReplayPcapOverUdp(
        e.path().string(), io::kVelodyneDataPort,
        io::Endpoint{"127.0.0.1", s.server().velodyne_port()}, 5000);
    EXPECT_GT(sent, 0);
    ASSERT_TRUE(s.WaitFor([](const ServeStats& st) { return st.processed == 1; })) << s.log();
    const ServeResult r = s.StopAndJoin();
    EXPECT_EQ(r.stats.velodyne_scans, 1);
    EXPECT_EQ(r.report.scans, 1);
    io::SequenceReader back(o.out_dir);
    ASSERT_EQ(back.size(), 1u);
    const std::size_t points = back.Read(0).scan.points_sensor->size();
    EXPECT_GT(points, 10000u);
    RecordProperty(e.path().stem().string() + "_points", std::to_string(points));
  }
  EXPECT_GT(tried, 0) << "no .pcap in " << dir;
}

std::string AllErrors(const RawDriver& d) {
  std::string all;
  for (const std::string& e : d.errors_) all += e + "\n";
  return all;
}

// Two servers on one --out used to journal the same ids into one file: the second is
// refused while the first runs, and the first's journal is untouched.
TEST(ServeDurabilityTest, ASecondServerOnTheSameRunFolderIsRefused) {
  const ServeOptions o = Options("serve_two_servers");
  RunningServer first(o);
  std::ostringstream log;
  try {
    Server second(o, log);
    FAIL() << "two servers on one run folder";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("in use by another roomex process"), std::string::npos)
        << e.what();
  }
  RawDriver d(first.port());
  ASSERT_TRUE(d.Send(ScanFrame(CycledScans(1)[0])));
  EXPECT_EQ(d.Ack().status, io::AckMessage::Status::kAccepted);
}

TEST(ServeDurabilityTest, ARunFolderWithFilesButNoJournalIsRefusedUnlessForced) {
  ServeOptions o = Options("serve_stale_folder");
  fs::create_directories(fs::path(o.out_dir) / "scans");
  std::ofstream(fs::path(o.out_dir) / "scans" / "scan_000009.pcd") << "an older run";
  std::ostringstream log;
  EXPECT_THROW(Server(o, log), std::runtime_error);
  EXPECT_TRUE(fs::exists(fs::path(o.out_dir) / "scans" / "scan_000009.pcd"));
  o.force = true;
  RunningServer s(o);
  EXPECT_FALSE(fs::exists(fs::path(o.out_dir) / "scans" / "scan_000009.pcd"));
}

// A pose at (1e6, 1e6) m used to be journaled and acknowledged, then throw bad_alloc in
// the pipeline and on every restart. It is now refused before the journal.
TEST(ServeDurabilityTest, AScanFarFromTheMapIsRefusedBeforeItIsJournaled) {
  const ServeOptions o = Options("serve_far_pose");
  const std::vector<Scan> scans = CycledScans(3);
  {
    RunningServer s(o);
    RawDriver d(s.port());
    ASSERT_TRUE(d.Send(ScanFrame(scans[0])));
    EXPECT_EQ(d.Ack().status, io::AckMessage::Status::kAccepted);
    ASSERT_TRUE(s.WaitFor([](const ServeStats& st) { return st.processed == 1; }));
    for (const double x : {1e6, 1e300}) {
      Scan far = scans[1];
      far.T_world_sensor.translation().head<2>() = Vec2(x, x);
      ASSERT_TRUE(d.Send(ScanFrame(far)));
      const io::AckMessage ack = d.Ack();
      EXPECT_EQ(ack.status, io::AckMessage::Status::kRefused);
      EXPECT_NE(ack.reason.find("scan 1: its pose"), std::string::npos) << ack.reason;
    }
    ASSERT_TRUE(d.Send(ScanFrame(scans[1])));
    EXPECT_EQ(d.Ack().status, io::AckMessage::Status::kAccepted);
  }
  const io::JournalRecovery rec =
      io::RecoverJournal((fs::path(o.out_dir) / io::kJournalFileName).string());
  EXPECT_EQ(rec.records, 2);
}

// A restart that fails halfway through its replay used to leave the previous run's
// decisions.jsonl rewritten (2,782 -> 1,074 bytes): it now waits in .previous_run/ and is
// put back, and the next restart succeeds.
TEST(ServeDurabilityTest, AFailedRestartLeavesThePreviousRunsFilesAsTheyWere) {
  ServeOptions o = Options("serve_failed_restart");
  const std::vector<Scan> scans = CycledScans(3);
  {
    RunningServer s(o);
    RawDriver d(s.port());
    for (const Scan& scan : scans) {
      ASSERT_TRUE(d.Send(ScanFrame(scan)));
      EXPECT_EQ(d.Ack().status, io::AckMessage::Status::kAccepted);
    }
    ASSERT_TRUE(s.WaitFor([](const ServeStats& st) { return st.processed == 3; }));
  }
  const std::string decisions = (fs::path(o.out_dir) / "decisions.jsonl").string();
  const std::string before = Slurp(decisions);
  ASSERT_FALSE(before.empty());
  o.test_hook = [](const char* point, int id) {
    if (std::string(point) == "replay" && id == 1) throw std::runtime_error("replay failed here");
  };
  std::ostringstream log;
  EXPECT_THROW(Server(o, log), std::runtime_error);
  EXPECT_EQ(Slurp(decisions), before);
  EXPECT_FALSE(fs::exists(fs::path(o.out_dir) / ".previous_run"));
  o.test_hook = nullptr;
  RunningServer again(o);
  EXPECT_EQ(again.server().stats().resumed_scans, 3);
  EXPECT_FALSE(fs::exists(fs::path(o.out_dir) / ".previous_run"));
}

TEST(ServeHostileClientTest, ASilentConnectionIsDroppedAtTheHandshakeDeadline) {
  ServeOptions o = Options("serve_handshake");
  o.handshake_timeout_s = 1.0;
  o.idle_timeout_s = 60.0;
  RunningServer s(o);
  RawDriver silent(s.port());
  EXPECT_TRUE(silent.UntilClosed(30.0));
  EXPECT_NE(AllErrors(silent).find("handshake timeout"), std::string::npos) << AllErrors(silent);
  EXPECT_EQ(s.server().stats().handshake_timeouts, 1);
}

TEST(ServeHostileClientTest, OneByteASecondCannotHoldTheServer) {
  ServeOptions o = Options("serve_slow_client");
  o.rate_grace_s = 1.0;
  o.min_rate_bytes_s = 1024.0;
  RunningServer s(o);
  RawDriver slow(s.port());
  ASSERT_TRUE(slow.Send(io::EncodeFrame(io::MessageType::kHeartbeat, "")));  // handshake
  const std::string frame = ScanFrame(CycledScans(1)[0]);
  bool closed = false;
  for (std::size_t i = 0; i < 30 && !closed; ++i) {
    if (!slow.Send(frame.substr(i, 1))) break;
    closed = slow.UntilClosed(0.25);
  }
  EXPECT_TRUE(closed || slow.UntilClosed(10.0));
  EXPECT_NE(AllErrors(slow).find("too slow"), std::string::npos) << AllErrors(slow);
  EXPECT_EQ(s.server().stats().slow_clients, 1);
}

TEST(ServeHostileClientTest, OthersAreToldTheServerIsBusyWhileADriverIsServed) {
  RunningServer s(Options("serve_busy"));
  RawDriver first(s.port());
  ASSERT_TRUE(first.Send(io::EncodeFrame(io::MessageType::kHeartbeat, "")));
  int refused = 0;
  for (int i = 0; i < 5; ++i) {
    io::TcpConnection other =
        io::TcpConnection::Connect(io::Endpoint{"127.0.0.1", s.port()}, 5000);
    io::FrameDecoder decoder;
    std::string bytes, chunk;
    for (int k = 0; k < 100 && bytes.find("busy") == std::string::npos; ++k) {
      chunk.clear();
      if (other.Read(&chunk, 100, 4096) == io::IoStatus::kClosed) break;
      bytes += chunk;
    }
    refused += bytes.find("busy: this server is serving another driver") != std::string::npos;
  }
  EXPECT_EQ(refused, 5);
  EXPECT_TRUE(s.WaitFor([](const ServeStats& st) { return st.busy_refusals == 5; }, 10.0));
  // The driver being served is not disturbed.
  ASSERT_TRUE(first.Send(ScanFrame(CycledScans(1)[0])));
  EXPECT_EQ(first.Ack().status, io::AckMessage::Status::kAccepted);
}

TEST(ServeHostileClientTest, WithATokenOnlyADriverThatPresentsItIsServed) {
  ServeOptions o = Options("serve_token");
  o.token_file = TempPath("serve_token.txt");
  std::ofstream(o.token_file) << "0123456789abcdef-secret\n";
  RunningServer s(o);
  {
    RawDriver intruder(s.port());
    ASSERT_TRUE(intruder.Send(io::EncodeFrame(io::MessageType::kBye, "")));
    EXPECT_TRUE(intruder.UntilClosed(10.0));
    EXPECT_NE(AllErrors(intruder).find("authentication failed"), std::string::npos);
  }
  {
    RawDriver wrong(s.port());
    ASSERT_TRUE(wrong.Send(io::EncodeFrame(io::MessageType::kHello, "x\ntoken: 0123456789abcdef-secreT")));
    EXPECT_TRUE(wrong.UntilClosed(10.0));
  }
  EXPECT_TRUE(s.WaitFor([](const ServeStats& st) { return st.auth_failures == 2; }, 10.0));
  RawDriver driver(s.port());
  ASSERT_TRUE(driver.Send(io::EncodeFrame(io::MessageType::kHello, "test\ntoken: 0123456789abcdef-secret")));
  ASSERT_TRUE(driver.Send(ScanFrame(CycledScans(1)[0])));
  EXPECT_EQ(driver.Ack().status, io::AckMessage::Status::kAccepted);
}

TEST(ServeHostileClientTest, ListeningBeyondLoopbackNeedsAToken) {
  ServeOptions o = Options("serve_remote");
  o.listen = io::Endpoint{"0.0.0.0", 0};
  try {
    o.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--token-file"), std::string::npos) << e.what();
  }
  o.insecure_listen = true;
  EXPECT_NO_THROW(o.Validate());
}

TEST(ServeTest, BadOptionsAreRefusedNamingTheField) {
  ServeOptions o = Options("serve_bad_options");
  o.max_queue = 0;
  std::ostringstream log;
  try {
    Server s(o, log);
    FAIL() << "max_queue 0 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_queue"), std::string::npos) << e.what();
  }
  o = Options("serve_bad_options");
  o.velodyne_pose = io::PoseMessage{};
  EXPECT_THROW(Server(o, log), std::invalid_argument);
}

TEST(ServeTest, ACorruptJournalIsRefusedAndLeftUntouched) {
  ServeOptions o = Options("serve_corrupt_journal");
  fs::create_directories(o.out_dir);
  const std::string journal = (fs::path(o.out_dir) / io::kJournalFileName).string();
  {
    io::Journal j(journal);
    for (const Scan& s : CycledScans(2)) j.Append(s);
  }
  std::string bytes = Slurp(journal);
  bytes[io::kJournalHeaderBytes + 20] ^= 0x01;  // inside the first record's payload
  std::ofstream(journal, std::ios::binary) << bytes;
  std::ostringstream log;
  EXPECT_THROW(Server(o, log), io::JournalError);
  EXPECT_EQ(Slurp(journal), bytes);
}

}  // namespace
}  // namespace roomex::app

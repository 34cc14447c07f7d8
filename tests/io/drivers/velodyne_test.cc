#include "io/drivers/velodyne.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "io/drivers/pcap.h"
#include "tests/io/drivers/velodyne_room.h"

namespace roomex::io {
namespace {

namespace fs = std::filesystem;
using namespace roomex::io::synthetic_velodyne;  // NOLINT: the synthetic room

double DistanceToBoxSurface(const pcl::PointXYZ& p) {
  return std::min({std::abs(std::abs(p.x) - 4.0), std::abs(std::abs(p.y) - 3.0),
                   std::abs(p.z + 1.0), std::abs(p.z - 1.5)});
}

// A GPS/IMU position packet (port 8308) as the HDL-32E sends: 512 bytes.
std::string PositionPacket() { return std::string(512, '\x01'); }

// An ARP request: an Ethernet frame that is not IPv4.
std::string ArpFrame() {
  std::string f(42, '\0');
  f[12] = 0x08;
  f[13] = 0x06;
  return f;
}

// Rewrites a little-endian pcap as big-endian (the global and record headers swapped).
std::string ToBigEndian(const std::string& le) {
  auto swap32 = [](std::string* s, std::size_t at) {
    std::reverse(s->begin() + at, s->begin() + at + 4);
  };
  auto swap16 = [](std::string* s, std::size_t at) {
    std::reverse(s->begin() + at, s->begin() + at + 2);
  };
  std::string be = le;
  swap32(&be, 0);
  swap16(&be, 4);
  swap16(&be, 6);
  for (std::size_t at : {8, 12, 16, 20}) swap32(&be, at);
  std::size_t off = 24;
  while (off + 16 <= be.size()) {
    const uint32_t incl = static_cast<uint8_t>(le[off + 8]) |
                          (static_cast<uint8_t>(le[off + 9]) << 8) |
                          (static_cast<uint8_t>(le[off + 10]) << 16);
    for (std::size_t k = 0; k < 16; k += 4) swap32(&be, off + k);
    off += 16 + incl;
  }
  return be;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(VelodyneTest, ElevationTablesAreTheManuals) {
  std::array<double, 16> v = Vlp16ElevationDeg();
  EXPECT_EQ(v[0], -15);
  EXPECT_EQ(v[1], 1);
  EXPECT_EQ(v[15], 15);
  std::sort(v.begin(), v.end());
  for (int i = 0; i < 16; ++i) EXPECT_EQ(v[i], -15 + 2 * i);
  const std::array<double, 32>& h = Hdl32eElevationDeg();
  EXPECT_EQ(h[0], -30.67);
  EXPECT_EQ(h[1], -9.33);
  EXPECT_EQ(h[15], 0.0);
  EXPECT_EQ(h[31], 10.67);
  EXPECT_EQ(*std::min_element(h.begin(), h.end()), -30.67);
  EXPECT_EQ(*std::max_element(h.begin(), h.end()), 10.67);
  EXPECT_DOUBLE_EQ(Vlp16VerticalOffsetMm()[0], 11.2);
  EXPECT_DOUBLE_EQ(Vlp16VerticalOffsetMm()[15], -11.2);
}

TEST(VelodyneTest, DecodesVlp16FiringsAtTheirInterpolatedAzimuths) {
  VelodynePacketSpec spec;
  spec.model = VelodyneModel::kVlp16;
  spec.timestamp_us = 123456;
  for (int b = 0; b < 12; ++b) spec.azimuth_centideg[b] = static_cast<uint16_t>(9000 + 40 * b);
  spec.distance_2mm[0][0] = 2500;   // laser 0 (-15 deg), first sequence: 5.000 m
  spec.distance_2mm[0][16] = 1000;  // laser 0, second sequence: 2.000 m
  spec.distance_2mm[0][5] = 1500;   // laser 5 (+5 deg): 3.000 m
  spec.distance_2mm[11][1] = 500;   // laser 1 (+1 deg) in the last block: 1.000 m
  spec.reflectivity[0][5] = 77;
  VelodynePacket p;
  std::string error;
  ASSERT_EQ(DecodeVelodynePacket(EncodeVelodynePacket(spec), &p, &error), PacketStatus::kOk)
      << error;
  EXPECT_EQ(p.model, VelodyneModel::kVlp16);
  EXPECT_EQ(p.return_mode, VelodyneReturnMode::kStrongest);
  EXPECT_EQ(p.timestamp_us, 123456u);
  EXPECT_EQ(p.zero_returns, 12 * 32 - 4);
  ASSERT_EQ(p.returns.size(), 4u);

  // Block 0, laser 0, sequence 0: azimuth 90 deg exactly, along +x (x = r cos w sin a).
  const VelodyneReturn& a = p.returns[0];
  EXPECT_EQ(a.laser, 0);
  EXPECT_FLOAT_EQ(a.azimuth_deg, 90.0f);
  EXPECT_NEAR(a.x_m, 5.0 * std::cos(15 * kDeg), 1e-5);
  EXPECT_NEAR(a.y_m, 0.0, 1e-5);
  EXPECT_NEAR(a.z_m, -5.0 * std::sin(15 * kDeg) + 0.0112, 1e-5);
  // Laser 5 fires 5 x 2.304 us into the 110.592 us block: +40 * 11.52 / 110.592 centideg.
  const VelodyneReturn& b = p.returns[1];
  EXPECT_EQ(b.laser, 5);
  EXPECT_EQ(b.reflectivity, 77);
  EXPECT_NEAR(b.azimuth_deg, 90.0 + 0.4 * 11.52 / 110.592, 1e-5);
  EXPECT_NEAR(b.range_m, 3.0, 1e-6);
  EXPECT_NEAR(b.z_m, 3.0 * std::sin(5 * kDeg) - 0.0037, 1e-5);
  // The second firing sequence is half a block later: +0.2 deg.
  const VelodyneReturn& c = p.returns[2];
  EXPECT_EQ(c.laser, 0);
  EXPECT_NEAR(c.azimuth_deg, 90.2, 1e-5);
  EXPECT_NEAR(c.x_m, 2.0 * std::cos(15 * kDeg) * std::sin(90.2 * kDeg), 1e-5);
  EXPECT_NEAR(c.y_m, 2.0 * std::cos(15 * kDeg) * std::cos(90.2 * kDeg), 1e-5);
  // The last block interpolates with the gap before it (0.4 deg).
  const VelodyneReturn& d = p.returns[3];
  EXPECT_NEAR(d.azimuth_deg, 94.4 + 0.4 * 2.304 / 110.592, 1e-4);
}

TEST(VelodyneTest, DecodesHdl32eWithItsElevationsAndWrapsTheAzimuth) {
  VelodynePacketSpec spec;
  spec.model = VelodyneModel::kHdl32e;
  for (int b = 0; b < 12; ++b)
    spec.azimuth_centideg[b] = static_cast<uint16_t>((35920 + 16 * b) % 36000);
  spec.distance_2mm[0][15] = 2500;  // laser 15: 0 deg elevation, 5 m
  spec.distance_2mm[0][0] = 1000;   // laser 0: -30.67 deg, 2 m
  spec.distance_2mm[5][0] = 1000;   // block 5 at azimuth 0.00
  VelodynePacket p;
  ASSERT_EQ(DecodeVelodynePacket(EncodeVelodynePacket(spec), &p), PacketStatus::kOk);
  EXPECT_EQ(p.model, VelodyneModel::kHdl32e);
  ASSERT_EQ(p.returns.size(), 3u);
  EXPECT_NEAR(p.returns[0].z_m, -2.0 * std::sin(30.67 * kDeg), 1e-5);
  EXPECT_NEAR(p.returns[0].azimuth_deg, 359.2, 1e-4);
  // Laser 15 fires 15 x 1.152 us into the 46.08 us cycle: +0.16 * 0.375 deg.
  EXPECT_NEAR(p.returns[1].azimuth_deg, 359.2 + 0.06, 1e-4);
  EXPECT_NEAR(p.returns[1].z_m, 0.0, 1e-6);
  EXPECT_NEAR(std::hypot(p.returns[1].x_m, p.returns[1].y_m), 5.0, 1e-5);
  EXPECT_NEAR(p.returns[2].azimuth_deg, 0.0, 1e-6);
  EXPECT_NEAR(p.returns[2].y_m, 2.0 * std::cos(30.67 * kDeg), 1e-5);  // azimuth 0 = +y
}

TEST(VelodyneTest, DualReturnBlocksShareTheirAzimuthPairwise) {
  VelodynePacketSpec spec;
  spec.return_mode_byte = 0x39;
  for (int b = 0; b < 12; ++b)
    spec.azimuth_centideg[b] = static_cast<uint16_t>(1000 + 40 * (b / 2));
  spec.distance_2mm[0][16] = 1000;  // first return, second sequence
  spec.distance_2mm[1][16] = 1200;  // the other return of the same firing
  VelodynePacket p;
  ASSERT_EQ(DecodeVelodynePacket(EncodeVelodynePacket(spec), &p), PacketStatus::kOk);
  EXPECT_EQ(p.return_mode, VelodyneReturnMode::kDual);
  ASSERT_EQ(p.returns.size(), 2u);
  // Both at 10.0 + 0.4 / 2 deg: the gap is taken to the next pair, not the twin block.
  EXPECT_NEAR(p.returns[0].azimuth_deg, 10.2, 1e-5);
  EXPECT_NEAR(p.returns[1].azimuth_deg, 10.2, 1e-5);
}

TEST(VelodyneTest, MalformedPacketsAreRefusedWithAReason) {
  VelodynePacketSpec spec;
  const std::string good = EncodeVelodynePacket(spec);
  VelodynePacket p;
  p.zero_returns = -7;  // untouched on refusal
  std::string error;
  EXPECT_EQ(DecodeVelodynePacket(good.substr(0, 1205), &p, &error), PacketStatus::kWrongSize);
  EXPECT_NE(error.find("1205 bytes, expected 1206"), std::string::npos) << error;
  EXPECT_EQ(DecodeVelodynePacket("", &p, &error), PacketStatus::kWrongSize);

  std::string bad = good;
  bad[300] = 0x12;  // block 3's flag
  EXPECT_EQ(DecodeVelodynePacket(bad, &p, &error), PacketStatus::kBadBlockFlag);
  EXPECT_NE(error.find("block 3 at byte 300: flag 0x12EE, expected 0xFFEE"), std::string::npos)
      << error;

  bad = good;
  bad[702] = static_cast<char>(36000 & 0xFF);  // block 7's azimuth = 360.00 deg
  bad[703] = static_cast<char>(36000 >> 8);
  EXPECT_EQ(DecodeVelodynePacket(bad, &p, &error), PacketStatus::kBadAzimuth);
  EXPECT_NE(error.find("block 7"), std::string::npos) << error;

  bad = good;
  bad[1205] = 0x28;  // VLP-32C: not supported
  EXPECT_EQ(DecodeVelodynePacket(bad, &p, &error), PacketStatus::kUnknownProduct);
  EXPECT_NE(error.find("product id 0x28"), std::string::npos) << error;

  bad = good;
  bad[1204] = 0x00;
  EXPECT_EQ(DecodeVelodynePacket(bad, &p, &error), PacketStatus::kUnknownReturnMode);
  EXPECT_EQ(p.zero_returns, -7);

  std::mt19937 rng(5);
  for (int i = 0; i < 100; ++i) {
    std::string junk(rng() % 2 ? 1206 : rng() % 3000, '\0');
    for (char& c : junk) c = static_cast<char>(rng());
    EXPECT_NE(DecodeVelodynePacket(junk, &p, &error), PacketStatus::kOk);
  }
}

TEST(VelodyneTest, StreamCountsRefusedPacketsAndGoesOn) {
  VelodyneStream stream;
  const std::vector<std::string> packets = RoomPackets(VelodyneModel::kVlp16, 0, 40, 3);
  EXPECT_EQ(stream.AddPayload(packets[0]), PacketStatus::kOk);
  EXPECT_EQ(stream.AddPayload("short"), PacketStatus::kWrongSize);
  std::string bad = packets[1];
  bad[0] = 0;
  EXPECT_EQ(stream.AddPayload(bad), PacketStatus::kBadBlockFlag);
  EXPECT_EQ(stream.AddPayload(packets[2]), PacketStatus::kOk);
  const VelodyneStats s = stream.stats();
  EXPECT_EQ(s.packets, 4);
  EXPECT_EQ(s.decoded_packets, 2);
  EXPECT_EQ(s.refused_total(), 2);
  EXPECT_EQ(s.refused.at(PacketStatus::kWrongSize), 1);
  EXPECT_EQ(s.refused.at(PacketStatus::kBadBlockFlag), 1);
  EXPECT_NE(s.last_error.find("packet 2: velodyne packet: block 0"), std::string::npos)
      << s.last_error;
}

struct Expected {
  VelodyneModel model;
  int step;            // centideg per block
  int points_per_rev;  // returns per revolution outside the window
};

class RoomPcapTest : public ::testing::TestWithParam<Expected> {};

// 3.2 revolutions starting at 100 deg, written to a pcap with position packets, an ARP
// frame and two malformed data packets mixed in, read back: two full revolutions (the
// first 260 deg are a partial revolution) whose points all lie on the box.
TEST_P(RoomPcapTest, SyntheticCaptureDecodesToFullRevolutionsOnTheBox) {
  const Expected e = GetParam();
  const int blocks_per_rev = 36000 / e.step;
  const int packets = static_cast<int>(3.2 * blocks_per_rev / 12);
  const std::vector<std::string> data = RoomPackets(e.model, 10000, e.step, packets);
  const std::string path =
      (fs::path(::testing::TempDir()) / (std::string("room_") + ToString(e.model) + ".pcap"))
          .string();
  {
    PcapWriter w(path);
    for (int i = 0; i < packets; ++i) {
      w.Write(1.7e9 + i * 1e-3, Udp(kVelodyneDataPort, data[i]));
      if (i % 50 == 0) w.Write(1.7e9 + i * 1e-3, Udp(kVelodynePositionPort, PositionPacket()));
    }
    w.Write(1.7e9 + 1, ArpFrame());
    w.Write(1.7e9 + 1, Udp(kVelodyneDataPort, data[0].substr(0, 600)));  // short
    std::string bad = data[0];
    bad[1100] = 0;  // block 11's flag
    w.Write(1.7e9 + 1, Udp(kVelodyneDataPort, bad));
    w.Close();
  }
  VelodynePcapOptions options;
  options.assembler.cut_at_first_return = false;  // cut at 0 deg
  const VelodynePcapResult r = ReadVelodynePcap(path, options);
  EXPECT_EQ(r.pcap_status, "");
  EXPECT_EQ(r.pcap_packets, packets + (packets + 49) / 50 + 3);
  EXPECT_EQ(r.other_port_packets, (packets + 49) / 50);
  EXPECT_EQ(r.non_udp_packets, 1);
  EXPECT_EQ(r.stats.packets, packets + 2);
  EXPECT_EQ(r.stats.decoded_packets, packets);
  EXPECT_EQ(r.stats.refused.at(PacketStatus::kWrongSize), 1);
  EXPECT_EQ(r.stats.refused.at(PacketStatus::kBadBlockFlag), 1);
  EXPECT_EQ(r.stats.revolutions, 2);
  EXPECT_EQ(r.stats.discarded_returns, (26000 / e.step) * 32);
  ASSERT_EQ(r.scans.size(), 2u);
  for (const Cloud::Ptr& scan : r.scans) {
    EXPECT_EQ(static_cast<int>(scan->size()), e.points_per_rev);
    double worst = 0.0;
    int floor = 0;
    for (const pcl::PointXYZ& p : *scan) {
      worst = std::max(worst, DistanceToBoxSurface(p));
      floor += std::abs(p.z + 1.0) < 0.003;
    }
    EXPECT_LT(worst, 0.002);  // 2 mm range units: at most 1 mm off along the beam
    EXPECT_GT(floor, 0);
  }
  // The same capture in big-endian byte order reads the same.
  const std::string be_path = path + ".be.pcap";
  { std::ofstream(be_path, std::ios::binary) << ToBigEndian(Slurp(path)); }
  const VelodynePcapResult be = ReadVelodynePcap(be_path, options);
  ASSERT_EQ(be.scans.size(), 2u);
  EXPECT_EQ(be.scans[1]->size(), r.scans[1]->size());
  EXPECT_EQ((*be.scans[1])[100].x, (*r.scans[1])[100].x);
}

INSTANTIATE_TEST_SUITE_P(Models, RoomPcapTest,
                         ::testing::Values(Expected{VelodyneModel::kVlp16, 40, 900 * 32 - 25 * 32},
                                           Expected{VelodyneModel::kHdl32e, 16,
                                                    2250 * 32 - 63 * 32}));

TEST(VelodyneTest, StacksSeveralRevolutionsIntoOneScanAndCutsWhereAsked) {
  RevolutionAssemblerOptions o;
  o.revolutions_per_scan = 2;
  o.cut_at_first_return = false;
  o.cut_azimuth_deg = 180.0;
  o.max_range_m = 4.0;  // drops the far corners of the box
  RevolutionAssembler assembler(o);
  VelodynePacket p;
  int out_of_range = 0;
  for (const std::string& bytes : RoomPackets(VelodyneModel::kVlp16, 0, 40, 250)) {
    ASSERT_EQ(DecodeVelodynePacket(bytes, &p), PacketStatus::kOk);
    for (const VelodyneReturn& r : p.returns) out_of_range += r.range_m > 4.0;
    assembler.Add(p);
  }
  // 250 packets = 3000 blocks = 1200 deg from 0 deg: passes the cut at 180 (start), 540
  // and 900 (two revolutions: one scan).
  EXPECT_EQ(assembler.stats().revolutions, 2);
  EXPECT_EQ(assembler.stats().scans, 1);
  EXPECT_EQ(assembler.stats().out_of_range_returns, out_of_range);
  const Cloud::Ptr scan = assembler.TakeScan();
  ASSERT_TRUE(scan);
  EXPECT_FALSE(assembler.TakeScan());
  for (const pcl::PointXYZ& q : *scan)
    ASSERT_LE(std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z), 4.02);
  EXPECT_GT(scan->size(), 10000u);
  EXPECT_LT(scan->size(), 2u * 28800u);
  o.cut_azimuth_deg = 360.0;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  o.cut_azimuth_deg = 0;
  o.revolutions_per_scan = 0;
  EXPECT_THROW(RevolutionAssembler{o}, std::invalid_argument);
}

TEST(PcapTest, TornLastRecordEndsReadingWithAMessage) {
  const std::string path = (fs::path(::testing::TempDir()) / "torn.pcap").string();
  const std::vector<std::string> data = RoomPackets(VelodyneModel::kVlp16, 0, 40, 200);
  {
    PcapWriter w(path);
    for (const std::string& d : data) w.Write(1.0, Udp(kVelodyneDataPort, d));
    w.Close();
  }
  fs::resize_file(path, fs::file_size(path) - 500);
  const VelodynePcapResult r = ReadVelodynePcap(path);
  EXPECT_EQ(r.pcap_packets, 199);
  EXPECT_NE(r.pcap_status.find("packet 199 at byte offset"), std::string::npos) << r.pcap_status;
  EXPECT_NE(r.pcap_status.find("the file ends inside the packet"), std::string::npos);
  // 199 packets = 955 deg from 0 deg: revolutions are cut at 359 deg (1 deg before the
  // first return) and 719 deg.
  EXPECT_EQ(r.scans.size(), 2u);
}

TEST(PcapTest, ImpossibleRecordLengthAndNonPcapFilesAreRefused) {
  const fs::path dir = ::testing::TempDir();
  const std::string path = (dir / "huge_record.pcap").string();
  {
    PcapWriter w(path);
    w.Write(1.0, Udp(kVelodyneDataPort, "x"));
    w.Close();
  }
  {
    std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(24 + 8);
    f.write("\xff\xff\xff\x7f", 4);  // captured length 2 GB
  }
  PcapReader reader(path);
  PcapPacket packet;
  EXPECT_EQ(reader.Next(&packet), PcapReader::Status::kCorrupt);
  EXPECT_NE(reader.message().find("packet 0 at byte offset 24: captured length 2147483647"),
            std::string::npos)
      << reader.message();

  const std::string text = (dir / "not.pcap").string();
  { std::ofstream(text) << "this is not a capture at all"; }
  try {
    PcapReader r(text);
    FAIL();
  } catch (const PcapError& e) {
    EXPECT_NE(std::string(e.what()).find("not a classic pcap file"), std::string::npos) << e.what();
  }
  { std::ofstream(text) << "abc"; }
  EXPECT_THROW(PcapReader{text}, PcapError);
  EXPECT_THROW(PcapReader{(dir / "does_not_exist.pcap").string()}, PcapError);
}

TEST(PcapTest, UdpParserRefusesWhatIsNotAWholeUdpDatagram) {
  const std::string ok = Udp(2368, "hello");
  UdpDatagram u;
  ASSERT_EQ(ParseUdpPacket(ok, kLinkTypeEthernet, &u), UdpParseStatus::kOk);
  EXPECT_EQ(u.payload, "hello");
  EXPECT_EQ(u.dst_port, 2368);
  EXPECT_EQ(u.src_ip, kSensorIp);
  EXPECT_EQ(ParseUdpPacket(ok.substr(0, 40), kLinkTypeEthernet, &u), UdpParseStatus::kTruncated);
  EXPECT_EQ(ParseUdpPacket(ArpFrame(), kLinkTypeEthernet, &u), UdpParseStatus::kNotIpv4);
  std::string tcp = ok;
  tcp[14 + 9] = 6;
  EXPECT_EQ(ParseUdpPacket(tcp, kLinkTypeEthernet, &u), UdpParseStatus::kNotUdp);
  std::string frag = ok;
  frag[14 + 6] = 0x20;  // more fragments
  EXPECT_EQ(ParseUdpPacket(frag, kLinkTypeEthernet, &u), UdpParseStatus::kFragment);
  // Raw IPv4 and an 802.1Q-tagged frame.
  const std::string raw = ok.substr(14);  // u.payload points into it
  ASSERT_EQ(ParseUdpPacket(raw, kLinkTypeRawIp, &u), UdpParseStatus::kOk);
  EXPECT_EQ(u.payload, "hello");
  std::string tagged = ok.substr(0, 12) + std::string("\x81\x00\x00\x05", 4) + ok.substr(12);
  ASSERT_EQ(ParseUdpPacket(tagged, kLinkTypeEthernet, &u), UdpParseStatus::kOk);
  EXPECT_EQ(u.payload, "hello");
  EXPECT_EQ(ParseUdpPacket(ok, 228, &u), UdpParseStatus::kUnsupportedLink);
  std::mt19937 rng(3);
  for (int i = 0; i < 500; ++i) {
    std::string junk = ok.substr(0, rng() % ok.size());
    for (int k = 0; k < 3 && !junk.empty(); ++k)
      junk[rng() % junk.size()] = static_cast<char>(rng());
    ParseUdpPacket(junk, kLinkTypeEthernet, &u);  // never reads out of bounds (ASan builds)
  }
}

TEST(VelodyneTest, FirstRevolutionStartsAtTheFirstReturnByDefault) {
  // 83 packets = 398 deg from 234.4 deg, like the VLP-16 example capture: one whole
  // revolution (900 blocks) although the stream never passes 0 deg twice.
  RevolutionAssembler assembler;
  VelodynePacket p;
  for (const std::string& bytes : RoomPackets(VelodyneModel::kVlp16, 23440, 40, 83)) {
    ASSERT_EQ(DecodeVelodynePacket(bytes, &p), PacketStatus::kOk);
    assembler.Add(p);
  }
  EXPECT_EQ(assembler.stats().revolutions, 1);
  EXPECT_EQ(assembler.stats().discarded_returns, 0);
  const Cloud::Ptr scan = assembler.TakeScan();
  ASSERT_TRUE(scan);
  EXPECT_EQ(scan->size(), 900u * 32 - 25 * 32);
}

TEST(VelodyneTest, DualReturnTwinBlocksDoNotCutARevolution) {
  // Dual return: 6 pairs of blocks per packet, each pair at one azimuth, 0.4 deg apart.
  RevolutionAssembler assembler;
  VelodynePacket p;
  for (int k = 0; k < 225; ++k) {  // 1.5 revolutions
    VelodynePacketSpec spec;
    spec.return_mode_byte = 0x39;
    for (int b = 0; b < 12; ++b) {
      spec.azimuth_centideg[b] = static_cast<uint16_t>((5000 + 40 * (6 * k + b / 2)) % 36000);
      spec.distance_2mm[b].fill(1000);
    }
    ASSERT_EQ(DecodeVelodynePacket(EncodeVelodynePacket(spec), &p), PacketStatus::kOk);
    assembler.Add(p);
  }
  EXPECT_EQ(assembler.stats().revolutions, 1);
  const Cloud::Ptr scan = assembler.TakeScan();
  ASSERT_TRUE(scan);
  EXPECT_EQ(scan->size(), 900u * 2 * 32);
}

TEST(VelodyneUdpTest, ReceiverAssemblesPacketsSentOverLoopback) {
  RevolutionAssemblerOptions cut_at_zero;
  cut_at_zero.cut_at_first_return = false;
  VelodyneUdpReceiver receiver(Endpoint{"127.0.0.1", 0}, cut_at_zero);
  ASSERT_NE(receiver.port(), 0);
  UdpSocket sender = UdpSocket::ForSending();
  const std::vector<std::string> data = RoomPackets(VelodyneModel::kVlp16, 10000, 40, 240);
  std::vector<Cloud::Ptr> scans;
  for (const std::string& d : data) {
    sender.SendTo(Endpoint{"127.0.0.1", receiver.port()}, d);
    Cloud::Ptr scan;
    // Loopback delivers before sendto returns; wait a little anyway.
    if (receiver.Receive(&scan, 0) == IoStatus::kOk) scans.push_back(scan);
  }
  sender.SendTo(Endpoint{"127.0.0.1", receiver.port()}, "garbage");
  Cloud::Ptr none;
  EXPECT_EQ(receiver.Receive(&none, 200), IoStatus::kTimeout);
  const VelodyneStats s = receiver.stats();
  EXPECT_EQ(s.packets, 241);
  EXPECT_EQ(s.refused_total(), 1);
  ASSERT_EQ(scans.size(), 2u);
  EXPECT_EQ(scans[0]->size(), 900u * 32 - 25 * 32);
}

TEST(VelodyneUdpTest, ReplaySendsOnlyTheDataPortPackets) {
  const std::string path = (fs::path(::testing::TempDir()) / "replay.pcap").string();
  const std::vector<std::string> data = RoomPackets(VelodyneModel::kHdl32e, 0, 16, 20);
  {
    PcapWriter w(path);
    for (const std::string& d : data) {
      w.Write(1.0, Udp(kVelodyneDataPort, d));
      w.Write(1.0, Udp(kVelodynePositionPort, PositionPacket()));
    }
    w.Close();
  }
  UdpSocket receiver = UdpSocket::Bind(Endpoint{"127.0.0.1", 0});
  // 20 packets (24 kB) fit any receive buffer: nothing is lost while replay runs.
  EXPECT_EQ(ReplayPcapOverUdp(path, kVelodyneDataPort, Endpoint{"127.0.0.1", receiver.port()}, 0),
            20);
  std::string payload;
  for (const std::string& d : data) {
    ASSERT_EQ(receiver.Receive(&payload, 1000), IoStatus::kOk);
    EXPECT_EQ(payload, d);
  }
  EXPECT_EQ(receiver.Receive(&payload, 50), IoStatus::kTimeout);
}

}  // namespace
}  // namespace roomex::io

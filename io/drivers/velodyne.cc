#include "io/drivers/velodyne.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>

#include "io/formats/bytes.h"
#include "io/drivers/pcap.h"

namespace roomex::io {
namespace {

constexpr std::size_t kBlocks = 12;
constexpr std::size_t kBlockBytes = 100;
constexpr std::size_t kChannels = 32;
constexpr std::size_t kTimestampAt = kBlocks * kBlockBytes;  // 1200
constexpr std::size_t kReturnModeAt = 1204;
constexpr std::size_t kProductAt = 1205;
constexpr uint8_t kProductVlp16 = 0x22;
constexpr uint8_t kProductHdl32e = 0x21;
constexpr uint16_t kAzimuthUnits = 36000;  // 0.01 deg per unit
constexpr double kDistanceUnitM = 0.002;
// Timing from the manuals, microseconds.
constexpr double kVlp16FiringUs = 2.304;
constexpr double kVlp16SequenceUs = 55.296;
constexpr double kVlp16BlockUs = 2 * kVlp16SequenceUs;  // two firing sequences per block
constexpr double kHdl32eFiringUs = 1.152;
constexpr double kHdl32eBlockUs = 46.08;
// A block-to-block azimuth step larger than this is not a spinning sensor's: such a
// block's firings keep the block's azimuth instead of being interpolated.
constexpr int kMaxInterpolatedGapUnits = 1000;  // 10 deg
constexpr double kDegToRad = M_PI / 180.0;

PacketStatus Refuse(PacketStatus s, const std::string& why, std::string* error) {
  if (error) *error = "velodyne packet: " + why;
  return s;
}

std::string Hex(unsigned v, int digits) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%0*X", digits, v);
  return buf;
}

}  // namespace

const char* ToString(VelodyneModel m) { return m == VelodyneModel::kVlp16 ? "VLP-16" : "HDL-32E"; }

const char* ToString(VelodyneReturnMode m) {
  switch (m) {
    case VelodyneReturnMode::kStrongest:
      return "strongest";
    case VelodyneReturnMode::kLast:
      return "last";
    case VelodyneReturnMode::kDual:
      return "dual";
  }
  return "unknown";
}

const char* ToString(PacketStatus s) {
  switch (s) {
    case PacketStatus::kOk:
      return "ok";
    case PacketStatus::kWrongSize:
      return "wrong_size";
    case PacketStatus::kBadBlockFlag:
      return "bad_block_flag";
    case PacketStatus::kBadAzimuth:
      return "bad_azimuth";
    case PacketStatus::kUnknownProduct:
      return "unknown_product";
    case PacketStatus::kUnknownReturnMode:
      return "unknown_return_mode";
  }
  return "unknown";
}

const std::array<double, 16>& Vlp16ElevationDeg() {
  static const std::array<double, 16> t = {-15, 1, -13, 3,  -11, 5,  -9, 7,
                                           -7,  9, -5,  11, -3,  13, -1, 15};
  return t;
}

const std::array<double, 16>& Vlp16VerticalOffsetMm() {
  static const std::array<double, 16> t = {11.2, -0.7, 9.7, -2.2, 8.1, -3.7, 6.6, -5.1,
                                           5.1,  -6.6, 3.7, -8.1, 2.2, -9.7, 0.7, -11.2};
  return t;
}

const std::array<double, 32>& Hdl32eElevationDeg() {
  static const std::array<double, 32> t = {
      -30.67, -9.33,  -29.33, -8.00,  -28.00, -6.67,  -26.67, -5.33,  -25.33, -4.00,  -24.00,
      -2.67,  -22.67, -1.33,  -21.33, 0.00,   -20.00, 1.33,   -18.67, 2.67,   -17.33, 4.00,
      -16.00, 5.33,   -14.67, 6.67,   -13.33, 8.00,   -12.00, 9.33,   -10.67, 10.67};
  return t;
}

PacketStatus DecodeVelodynePacket(std::string_view payload, VelodynePacket* out,
                                  std::string* error) {
  if (payload.size() != kVelodynePacketBytes) {
    return Refuse(
        PacketStatus::kWrongSize,
        std::to_string(payload.size()) + " bytes, expected " + std::to_string(kVelodynePacketBytes),
        error);
  }
  const char* p = payload.data();
  const uint8_t product = static_cast<uint8_t>(p[kProductAt]);
  VelodyneModel model;
  if (product == kProductVlp16) {
    model = VelodyneModel::kVlp16;
  } else if (product == kProductHdl32e) {
    model = VelodyneModel::kHdl32e;
  } else {
    return Refuse(PacketStatus::kUnknownProduct,
                  "product id " + Hex(product, 2) +
                      " at byte 1205 is neither 0x22 (VLP-16) "
                      "nor 0x21 (HDL-32E)",
                  error);
  }
  const uint8_t mode_byte = static_cast<uint8_t>(p[kReturnModeAt]);
  VelodyneReturnMode mode;
  switch (mode_byte) {
    case 0x37:
      mode = VelodyneReturnMode::kStrongest;
      break;
    case 0x38:
      mode = VelodyneReturnMode::kLast;
      break;
    case 0x39:
      mode = VelodyneReturnMode::kDual;
      break;
    default:
      return Refuse(PacketStatus::kUnknownReturnMode,
                    "return mode " + Hex(mode_byte, 2) + " at byte 1204 is not 0x37, 0x38 or 0x39",
                    error);
  }
  std::array<int, kBlocks> azimuth{};
  for (std::size_t b = 0; b < kBlocks; ++b) {
    const char* block = p + b * kBlockBytes;
    const uint16_t flag = static_cast<uint16_t>((static_cast<uint8_t>(block[0]) << 8) |
                                                static_cast<uint8_t>(block[1]));
    if (flag != 0xFFEE) {
      return Refuse(PacketStatus::kBadBlockFlag,
                    "block " + std::to_string(b) + " at byte " + std::to_string(b * kBlockBytes) +
                        ": flag " + Hex(flag, 4) + ", expected 0xFFEE",
                    error);
    }
    azimuth[b] = LoadLe16(block + 2);
    if (azimuth[b] >= kAzimuthUnits) {
      return Refuse(PacketStatus::kBadAzimuth,
                    "block " + std::to_string(b) + " at byte " +
                        std::to_string(b * kBlockBytes + 2) + ": azimuth " +
                        std::to_string(azimuth[b] / 100.0) + " deg is not below 360",
                    error);
    }
  }

  out->model = model;
  out->return_mode = mode;
  out->timestamp_us = LoadLe32(p + kTimestampAt);
  out->returns.clear();
  out->zero_returns = 0;
  const bool vlp16 = model == VelodyneModel::kVlp16;
  const std::size_t step = mode == VelodyneReturnMode::kDual ? 2 : 1;
  for (std::size_t b = 0; b < kBlocks; ++b) {
    // Azimuth advance over this block's duration: to the next block (pair), or for the
    // last one the advance from the one before.
    const std::size_t first = b - b % step;
    const int gap = first + step < kBlocks
                        ? (azimuth[first + step] - azimuth[first] + kAzimuthUnits) % kAzimuthUnits
                        : (azimuth[first] - azimuth[first - step] + kAzimuthUnits) % kAzimuthUnits;
    const double use_gap = gap <= kMaxInterpolatedGapUnits ? gap : 0.0;
    const char* block = p + b * kBlockBytes;
    for (std::size_t ch = 0; ch < kChannels; ++ch) {
      const uint16_t raw = LoadLe16(block + 4 + 3 * ch);
      if (raw == 0) {
        ++out->zero_returns;
        continue;
      }
      int laser;
      double elevation_deg, fraction, z_offset_m = 0.0;
      if (vlp16) {
        laser = static_cast<int>(ch % 16);
        const int sequence = static_cast<int>(ch / 16);
        elevation_deg = Vlp16ElevationDeg()[laser];
        z_offset_m = Vlp16VerticalOffsetMm()[laser] * 1e-3;
        fraction = (laser * kVlp16FiringUs + sequence * kVlp16SequenceUs) / kVlp16BlockUs;
      } else {
        laser = static_cast<int>(ch);
        elevation_deg = Hdl32eElevationDeg()[laser];
        fraction = laser * kHdl32eFiringUs / kHdl32eBlockUs;
      }
      double az_deg = (azimuth[b] + use_gap * fraction) / 100.0;
      if (az_deg >= 360.0) az_deg -= 360.0;
      const double r = raw * kDistanceUnitM;
      const double w = elevation_deg * kDegToRad;
      const double a = az_deg * kDegToRad;
      VelodyneReturn ret;
      ret.x_m = static_cast<float>(r * std::cos(w) * std::sin(a));
      ret.y_m = static_cast<float>(r * std::cos(w) * std::cos(a));
      ret.z_m = static_cast<float>(r * std::sin(w) + z_offset_m);
      ret.range_m = static_cast<float>(r);
      ret.azimuth_deg = static_cast<float>(az_deg);
      ret.laser = static_cast<uint8_t>(laser);
      ret.reflectivity = static_cast<uint8_t>(block[4 + 3 * ch + 2]);
      out->returns.push_back(ret);
    }
  }
  return PacketStatus::kOk;
}

std::string EncodeVelodynePacket(const VelodynePacketSpec& spec) {
  std::string p(kVelodynePacketBytes, '\0');
  for (std::size_t b = 0; b < kBlocks; ++b) {
    char* block = p.data() + b * kBlockBytes;
    block[0] = static_cast<char>(0xFF);
    block[1] = static_cast<char>(0xEE);
    block[2] = static_cast<char>(spec.azimuth_centideg[b] & 0xFF);
    block[3] = static_cast<char>(spec.azimuth_centideg[b] >> 8);
    for (std::size_t ch = 0; ch < kChannels; ++ch) {
      block[4 + 3 * ch] = static_cast<char>(spec.distance_2mm[b][ch] & 0xFF);
      block[4 + 3 * ch + 1] = static_cast<char>(spec.distance_2mm[b][ch] >> 8);
      block[4 + 3 * ch + 2] = static_cast<char>(spec.reflectivity[b][ch]);
    }
  }
  for (int i = 0; i < 4; ++i) {
    p[kTimestampAt + i] = static_cast<char>((spec.timestamp_us >> (8 * i)) & 0xFF);
  }
  p[kReturnModeAt] = static_cast<char>(spec.return_mode_byte);
  p[kProductAt] =
      static_cast<char>(spec.model == VelodyneModel::kVlp16 ? kProductVlp16 : kProductHdl32e);
  return p;
}

void RevolutionAssemblerOptions::Validate() const {
  if (revolutions_per_scan < 1 || revolutions_per_scan > 1000) {
    throw std::invalid_argument("revolutions_per_scan: must be in [1, 1000]");
  }
  if (!(cut_azimuth_deg >= 0.0 && cut_azimuth_deg < 360.0)) {
    throw std::invalid_argument("cut_azimuth_deg: must be in [0, 360)");
  }
  if (!(min_range_m >= 0.0)) throw std::invalid_argument("min_range_m: must be >= 0");
  if (!(max_range_m > min_range_m)) {
    throw std::invalid_argument("max_range_m: must be greater than min_range_m");
  }
}

int64_t VelodyneStats::refused_total() const {
  int64_t n = 0;
  for (const auto& [status, count] : refused) n += count;
  return n;
}

RevolutionAssembler::RevolutionAssembler(const RevolutionAssemblerOptions& options)
    : options_(options), current_(new Cloud) {
  options_.Validate();
}

void RevolutionAssembler::Add(const VelodynePacket& packet) {
  stats_.returns += static_cast<int64_t>(packet.returns.size());
  stats_.zero_returns += packet.zero_returns;
  for (const VelodyneReturn& r : packet.returns) {
    const double az = r.azimuth_deg;
    if (!have_prev_) {
      unwrapped_deg_ = az;
      if (options_.cut_at_first_return) {
        next_cut_deg_ = az;
      } else {
        // The first pass of the cut at or after this azimuth.
        next_cut_deg_ = options_.cut_azimuth_deg;
        while (next_cut_deg_ < az) next_cut_deg_ += 360.0;
      }
      have_prev_ = true;
    } else {
      double step = az - prev_azimuth_deg_;
      if (step > 180.0) step -= 360.0;
      if (step <= -180.0) step += 360.0;
      unwrapped_deg_ += step;
    }
    prev_azimuth_deg_ = az;
    // A return at the cut (within rounding) begins the new revolution.
    while (unwrapped_deg_ >= next_cut_deg_ - 1e-6) {
      next_cut_deg_ += 360.0;
      if (!started_) {
        started_ = true;
        continue;
      }
      ++stats_.revolutions;
      if (++revolutions_in_scan_ == options_.revolutions_per_scan) {
        current_->width = static_cast<uint32_t>(current_->size());
        current_->height = 1;
        current_->is_dense = true;
        done_.push_back(current_);
        ++stats_.scans;
        current_.reset(new Cloud);
        revolutions_in_scan_ = 0;
      }
    }
    if (r.range_m < options_.min_range_m || r.range_m > options_.max_range_m) {
      ++stats_.out_of_range_returns;
      continue;
    }
    if (!started_) {
      ++stats_.discarded_returns;
      continue;
    }
    if (current_->empty()) current_->header.stamp = packet.timestamp_us;
    current_->push_back(pcl::PointXYZ(r.x_m, r.y_m, r.z_m));
  }
}

Cloud::Ptr RevolutionAssembler::TakeScan() {
  if (done_.empty()) return nullptr;
  Cloud::Ptr scan = done_.front();
  done_.pop_front();
  return scan;
}

VelodyneStream::VelodyneStream(const RevolutionAssemblerOptions& options) : assembler_(options) {}

PacketStatus VelodyneStream::AddPayload(std::string_view payload) {
  ++packets_.packets;
  std::string error;
  const PacketStatus s = DecodeVelodynePacket(payload, &packet_, &error);
  if (s != PacketStatus::kOk) {
    ++packets_.refused[s];
    packets_.last_error = "packet " + std::to_string(packets_.packets - 1) + ": " + error;
    return s;
  }
  ++packets_.decoded_packets;
  assembler_.Add(packet_);
  return s;
}

VelodyneStats VelodyneStream::stats() const {
  VelodyneStats s = assembler_.stats();
  s.packets = packets_.packets;
  s.decoded_packets = packets_.decoded_packets;
  s.refused = packets_.refused;
  s.last_error = packets_.last_error;
  return s;
}

void VelodynePcapOptions::Validate() const {
  if (data_port == 0) throw std::invalid_argument("data_port: must be in [1, 65535]");
  assembler.Validate();
}

VelodynePcapResult ReadVelodynePcap(const std::string& path, const VelodynePcapOptions& options) {
  options.Validate();
  PcapReader reader(path);
  VelodyneStream stream(options.assembler);
  VelodynePcapResult result;
  PcapPacket packet;
  for (;;) {
    const PcapReader::Status s = reader.Next(&packet);
    if (s != PcapReader::Status::kPacket) {
      if (s != PcapReader::Status::kEnd) result.pcap_status = reader.message();
      break;
    }
    ++result.pcap_packets;
    UdpDatagram udp;
    if (ParseUdpPacket(packet.data, reader.link_type(), &udp) != UdpParseStatus::kOk) {
      ++result.non_udp_packets;
      continue;
    }
    if (udp.dst_port != options.data_port) {
      ++result.other_port_packets;
      continue;
    }
    stream.AddPayload(udp.payload);
    while (stream.HasScan()) result.scans.push_back(stream.TakeScan());
  }
  result.stats = stream.stats();
  return result;
}

VelodyneUdpReceiver::VelodyneUdpReceiver(const Endpoint& at,
                                         const RevolutionAssemblerOptions& options)
    : socket_(UdpSocket::Bind(at)), stream_(options) {}

IoStatus VelodyneUdpReceiver::Receive(Cloud::Ptr* scan, int timeout_ms) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    if (stream_.HasScan()) {
      *scan = stream_.TakeScan();
      return IoStatus::kOk;
    }
    // Even with no time left, what is already queued is taken.
    const auto left = std::max<int64_t>(
        0, std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count());
    if (socket_.Receive(&buffer_, static_cast<int>(left)) == IoStatus::kTimeout) {
      return IoStatus::kTimeout;
    }
    stream_.AddPayload(buffer_);
  }
}

int64_t ReplayPcapOverUdp(const std::string& path, uint16_t data_port, const Endpoint& to,
                          double packets_per_second) {
  PcapReader reader(path);
  UdpSocket socket = UdpSocket::ForSending();
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  int64_t sent = 0;
  PcapPacket packet;
  while (reader.Next(&packet) == PcapReader::Status::kPacket) {
    UdpDatagram udp;
    if (ParseUdpPacket(packet.data, reader.link_type(), &udp) != UdpParseStatus::kOk ||
        udp.dst_port != data_port) {
      continue;
    }
    if (packets_per_second > 0) {
      std::this_thread::sleep_until(start +
                                    std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(sent / packets_per_second)));
    }
    socket.SendTo(to, udp.payload);
    ++sent;
  }
  return sent;
}

}  // namespace roomex::io

// Velodyne VLP-16 and HDL-32E data packets, decoded as the user manuals define them, and
// assembled into stationary scans of full revolutions.
//
// A data packet is a 1206-byte UDP payload (destination port 2368):
//   12 blocks of 100 bytes: flag 0xFFEE (bytes FF EE), azimuth u16 LE in 0.01 deg,
//     32 x {distance u16 LE in 2 mm units, reflectivity u8}
//   timestamp u32 LE (microseconds past the hour), return mode u8 (0x37 strongest,
//   0x38 last, 0x39 dual), product id u8 (0x22 VLP-16, 0x21 HDL-32E).
// VLP-16: a block holds two firing sequences of lasers 0..15; the block's azimuth is the
//   first sequence's, and each firing's azimuth is interpolated with the gap to the next
//   block: az + gap * (k * 2.304 us + s * 55.296 us) / 110.592 us for laser k of
//   sequence s (dual return: blocks come in pairs of equal azimuth, the gap is taken to
//   the next pair). Elevations -15..15 deg interleaved (laser 0 = -15, 1 = +1, 2 = -13
//   ...), with the manual's vertical offsets (+11.2 mm .. -11.2 mm) added to z.
// HDL-32E: a block holds one firing of lasers 0..31, 1.152 us apart in a 46.08 us cycle
//   (the azimuth of laser k is interpolated the same way); elevations -30.67..10.67 deg
//   interleaved (laser 0 = -30.67, 1 = -9.33, ...).
// Points use the manuals' sensor frame: x = r cos(w) sin(a), y = r cos(w) cos(a),
// z = r sin(w), for elevation w and azimuth a (clockwise seen from above, 0 = +y): y is
// ahead at azimuth 0, x to the right, z up (right-handed). Metres. A distance of 0 means
// no return and is dropped (counted).
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "io/net/socket.h"
#include "stages/types.h"

namespace roomex::io {

inline constexpr std::size_t kVelodynePacketBytes = 1206;
inline constexpr uint16_t kVelodyneDataPort = 2368;
inline constexpr uint16_t kVelodynePositionPort = 8308;  // GPS/IMU packets (HDL-32E)

enum class VelodyneModel { kVlp16, kHdl32e };
const char* ToString(VelodyneModel m);
enum class VelodyneReturnMode { kStrongest, kLast, kDual };
const char* ToString(VelodyneReturnMode m);

// Elevation (vertical angle) of each laser id, degrees, from the manuals.
const std::array<double, 16>& Vlp16ElevationDeg();
const std::array<double, 32>& Hdl32eElevationDeg();
// VLP-16 vertical offset of each laser id, millimetres (added to z).
const std::array<double, 16>& Vlp16VerticalOffsetMm();

struct VelodyneReturn {
  float x_m = 0, y_m = 0, z_m = 0;  // sensor frame (see the top of this file)
  float range_m = 0;                // distance along the beam
  float azimuth_deg = 0;            // of this firing, [0, 360)
  uint8_t laser = 0;                // laser id: row of the elevation table
  uint8_t reflectivity = 0;
};

struct VelodynePacket {
  VelodyneModel model = VelodyneModel::kVlp16;
  VelodyneReturnMode return_mode = VelodyneReturnMode::kStrongest;
  uint32_t timestamp_us = 0;            // microseconds past the hour
  std::vector<VelodyneReturn> returns;  // non-zero distances, in firing order
  int zero_returns = 0;                 // firings without a return (dropped)
};

enum class PacketStatus {
  kOk,
  kWrongSize,          // not 1206 bytes
  kBadBlockFlag,       // a block does not start with FF EE
  kBadAzimuth,         // an azimuth of 360.00 deg or more
  kUnknownProduct,     // factory byte neither 0x22 (VLP-16) nor 0x21 (HDL-32E)
  kUnknownReturnMode,  // factory byte neither 0x37, 0x38 nor 0x39
};
const char* ToString(PacketStatus s);

// Decodes one UDP payload. On refusal `out` is unchanged and `error` (optional) says why,
// naming the block and the byte offset.
PacketStatus DecodeVelodynePacket(std::string_view payload, VelodynePacket* out,
                                  std::string* error = nullptr);

// Everything needed to write a synthetic packet (tests, replays): the inverse of the
// decoder for block azimuths and raw distances.
struct VelodynePacketSpec {
  VelodyneModel model = VelodyneModel::kVlp16;
  uint8_t return_mode_byte = 0x37;
  uint32_t timestamp_us = 0;
  std::array<uint16_t, 12> azimuth_centideg{};              // per block
  std::array<std::array<uint16_t, 32>, 12> distance_2mm{};  // per block and channel
  std::array<std::array<uint8_t, 32>, 12> reflectivity{};
};
std::string EncodeVelodynePacket(const VelodynePacketSpec& spec);

struct RevolutionAssemblerOptions {
  int revolutions_per_scan = 1;     // full 360 deg turns stacked into one stationary scan
  bool cut_at_first_return = true;  // revolutions begin at the first return's azimuth (no
                                    // partial turn is wasted); if false, at the next pass of:
  double cut_azimuth_deg = 0.0;     // deg in [0, 360): where revolutions begin and end
  double min_range_m = 0.0;         // m; returns closer than this are dropped (counted)
  double max_range_m = 200.0;       // m; returns farther than this are dropped (counted)
  void Validate() const;            // throws std::invalid_argument naming the field
};

struct VelodyneStats {
  int64_t packets = 0;                      // payloads offered (data port)
  int64_t decoded_packets = 0;              // of those, decoded
  std::map<PacketStatus, int64_t> refused;  // the others, by reason
  std::string last_error;                   // message of the latest refused packet
  int64_t returns = 0;                      // non-zero returns decoded
  int64_t zero_returns = 0;                 // firings without a return
  int64_t out_of_range_returns = 0;         // dropped by min_range_m / max_range_m
  int revolutions = 0;                      // complete revolutions assembled
  int64_t discarded_returns = 0;            // before the first cut (a partial revolution)
  int scans = 0;                            // scans completed
  int64_t refused_total() const;
};

// Cuts a stream of decoded packets into stationary scans of whole revolutions. The
// azimuth is unwrapped (each step taken in (-180, 180] deg) and a revolution ends each
// time it has advanced 360 deg past its start, so the twin blocks of dual-return packets,
// which step back to the same azimuth, never cut one. By default the first revolution
// starts at the first return; with cut_at_first_return = false revolutions start at
// cut_azimuth_deg and the returns before its first pass (a partial revolution) are
// discarded. Every revolutions_per_scan revolutions complete a scan (a Cloud in the
// sensor frame, header.stamp = timestamp_us of its first return's packet).
class RevolutionAssembler {
 public:
  explicit RevolutionAssembler(const RevolutionAssemblerOptions& options = {});
  void Add(const VelodynePacket& packet);
  bool HasScan() const { return !done_.empty(); }
  Cloud::Ptr TakeScan();  // the oldest completed scan, or nullptr
  // Counters of returns and revolutions (packet counters are the stream's).
  const VelodyneStats& stats() const { return stats_; }

 private:
  RevolutionAssemblerOptions options_;
  VelodyneStats stats_;
  bool started_ = false;  // collecting: the first cut has been passed
  bool have_prev_ = false;
  double prev_azimuth_deg_ = 0.0;  // previous return's azimuth
  double unwrapped_deg_ = 0.0;     // azimuth travelled, unwrapped
  double next_cut_deg_ = 0.0;      // unwrapped azimuth at which the next revolution begins
  int revolutions_in_scan_ = 0;
  Cloud::Ptr current_;
  std::deque<Cloud::Ptr> done_;
};

// Decoder + counters + assembler: UDP payloads in, scans out.
class VelodyneStream {
 public:
  explicit VelodyneStream(const RevolutionAssemblerOptions& options = {});
  // One payload from the data port. A malformed payload is counted and refused.
  PacketStatus AddPayload(std::string_view payload);
  bool HasScan() const { return assembler_.HasScan(); }
  Cloud::Ptr TakeScan() { return assembler_.TakeScan(); }
  VelodyneStats stats() const;  // the packet counters merged with the assembler's

 private:
  RevolutionAssembler assembler_;
  VelodyneStats packets_;
  VelodynePacket packet_;
};

struct VelodynePcapOptions {
  uint16_t data_port = kVelodyneDataPort;  // UDP destination port of the data packets
  RevolutionAssemblerOptions assembler;
  void Validate() const;  // throws std::invalid_argument naming the field
};

struct VelodynePcapResult {
  std::vector<Cloud::Ptr> scans;   // completed scans, in order
  VelodyneStats stats;             // of the data-port packets
  int64_t pcap_packets = 0;        // records in the file
  int64_t other_port_packets = 0;  // UDP to another port (e.g. 8308 position packets)
  int64_t non_udp_packets = 0;     // ARP, TCP, fragments, ...
  std::string pcap_status;         // "" when the file ended cleanly, else why it stopped
};
// Reads a capture and assembles the scans of its data packets. Throws PcapError when the
// file cannot be opened or is not a pcap; a torn last record ends reading (pcap_status).
VelodynePcapResult ReadVelodynePcap(const std::string& path,
                                    const VelodynePcapOptions& options = {});

// Takes Velodyne packets from a UDP port into a VelodyneStream.
class VelodyneUdpReceiver {
 public:
  // Binds `at` (port 0: the system picks one, see port()). Throws SocketError.
  explicit VelodyneUdpReceiver(const Endpoint& at, const RevolutionAssemblerOptions& options = {});
  uint16_t port() const { return socket_.port(); }
  // Receives packets until a scan is complete (kOk, `scan` set) or `timeout_ms` passes
  // without one (kTimeout; what arrived stays in the assembler).
  IoStatus Receive(Cloud::Ptr* scan, int timeout_ms);
  VelodyneStats stats() const { return stream_.stats(); }

 private:
  UdpSocket socket_;
  VelodyneStream stream_;
  std::string buffer_;
};

// Sends the data-port packets of a capture to `to` over UDP, `packets_per_second` at most
// (0: as fast as possible). Returns the number sent. Throws PcapError / SocketError.
int64_t ReplayPcapOverUdp(const std::string& path, uint16_t data_port, const Endpoint& to,
                          double packets_per_second);

}  // namespace roomex::io

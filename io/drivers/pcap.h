// Classic libpcap capture files (not pcapng) and the Ethernet / IPv4 / UDP layers inside
// them: enough to read and write recorded Velodyne traffic.
//
// File: a 24-byte global header (magic 0xa1b2c3d4 for microsecond or 0xa1b23c4d for
// nanosecond stamps, written in either byte order: a swapped magic means every field is
// big-endian; version 2.4; snaplen; link type), then per packet a 16-byte record header
// (seconds, micro/nanoseconds, captured length, original length) and the captured bytes.
#pragma once

#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace roomex::io {

class PcapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Link-layer types (the header's "network" field) this reader understands.
inline constexpr uint32_t kLinkTypeEthernet = 1;
inline constexpr uint32_t kLinkTypeRawIp = 101;
inline constexpr uint32_t kLinkTypeLinuxSll = 113;

struct PcapPacket {
  double stamp_s = 0.0;         // capture time, seconds since the epoch
  uint32_t original_bytes = 0;  // length on the wire (data may be cut at the snaplen)
  std::string data;             // captured bytes, starting at the link layer
};

class PcapReader {
 public:
  // Opens and checks the global header; throws PcapError naming the file.
  explicit PcapReader(const std::string& path);

  enum class Status {
    kPacket,     // `packet` holds the next one
    kEnd,        // clean end of the file
    kTruncated,  // the file ends inside a record (see message()); no more packets
    kCorrupt,    // an impossible record header, e.g. a captured length past the snaplen
                 // (see message()); no more packets
  };
  // Reads the next record. message() names the file, the record index and its byte
  // offset when the answer is kTruncated or kCorrupt.
  Status Next(PcapPacket* packet);

  uint32_t link_type() const { return link_type_; }
  uint32_t snaplen() const { return snaplen_; }
  bool swapped() const { return swapped_; }  // big-endian file
  bool nanosecond() const { return nanosecond_; }
  int packets_read() const { return packets_read_; }
  const std::string& message() const { return message_; }  // why kTruncated/kCorrupt

 private:
  uint32_t U32(const char* p) const;

  std::string path_;
  std::ifstream in_;
  uint64_t offset_ = 0;
  uint32_t link_type_ = 0;
  uint32_t snaplen_ = 0;
  bool swapped_ = false;
  bool nanosecond_ = false;
  int packets_read_ = 0;
  std::string message_;
};

// Writes a little-endian, microsecond pcap file.
class PcapWriter {
 public:
  // Throws PcapError naming the file when it cannot be created.
  PcapWriter(const std::string& path, uint32_t link_type = kLinkTypeEthernet,
             uint32_t snaplen = 65535);
  void Write(double stamp_s, std::string_view data);  // throws PcapError on a write error
  void Close();                                       // flushes; throws on a write error

 private:
  std::string path_;
  std::ofstream out_;
  uint32_t snaplen_;
};

struct UdpDatagram {
  uint32_t src_ip = 0;  // host byte order, e.g. 192.168.1.201 = 0xC0A801C9
  uint32_t dst_ip = 0;
  uint16_t src_port = 0;
  uint16_t dst_port = 0;
  std::string_view payload;  // points into the packet's bytes
};

enum class UdpParseStatus {
  kOk,
  kNotIpv4,    // another EtherType (ARP, IPv6, ...)
  kNotUdp,     // IPv4 but another protocol (TCP, ICMP, ...)
  kFragment,   // a fragment of a larger IPv4 datagram (not reassembled)
  kTruncated,  // a header or the UDP length runs past the captured bytes
  kUnsupportedLink,
};
const char* ToString(UdpParseStatus s);

// Finds the UDP datagram in one captured packet of link type `link_type` (Ethernet with
// optional 802.1Q tags, raw IPv4, or Linux cooked capture).
UdpParseStatus ParseUdpPacket(std::string_view packet, uint32_t link_type, UdpDatagram* out);

// An Ethernet II + IPv4 + UDP packet carrying `payload` (valid IPv4 header checksum, UDP
// checksum 0 = none): what a pcap of a Velodyne holds.
std::string BuildEthernetUdpPacket(uint32_t src_ip, uint32_t dst_ip, uint16_t src_port,
                                   uint16_t dst_port, std::string_view payload);

}  // namespace roomex::io

#include "io/drivers/pcap.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "io/formats/bytes.h"

namespace roomex::io {
namespace {

constexpr uint32_t kMagicMicro = 0xa1b2c3d4u;
constexpr uint32_t kMagicNano = 0xa1b23c4du;
constexpr uint32_t kMaxRecordBytes = 262144;  // libpcap's own upper bound on a snaplen

uint32_t Swap32(uint32_t v) {
  return (v >> 24) | ((v >> 8) & 0xFF00u) | ((v << 8) & 0xFF0000u) | (v << 24);
}
uint16_t Be16(const char* p) {
  const auto* u = reinterpret_cast<const unsigned char*>(p);
  return static_cast<uint16_t>((u[0] << 8) | u[1]);
}
uint32_t Be32(const char* p) { return (static_cast<uint32_t>(Be16(p)) << 16) | Be16(p + 2); }
void PutBe16(uint16_t v, std::string* out) {
  out->push_back(static_cast<char>(v >> 8));
  out->push_back(static_cast<char>(v & 0xFF));
}
void PutBe32(uint32_t v, std::string* out) {
  PutBe16(static_cast<uint16_t>(v >> 16), out);
  PutBe16(static_cast<uint16_t>(v & 0xFFFF), out);
}

constexpr uint16_t kEtherTypeIpv4 = 0x0800;
constexpr uint16_t kEtherTypeVlan = 0x8100;
constexpr uint16_t kEtherTypeQinQ = 0x88a8;
constexpr uint8_t kIpProtoUdp = 17;

}  // namespace

PcapReader::PcapReader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
  if (!in_) throw PcapError(path + ": cannot open the capture");
  char h[24];
  in_.read(h, sizeof h);
  if (in_.gcount() != static_cast<std::streamsize>(sizeof h)) {
    throw PcapError(path + ": shorter than a pcap header (" + std::to_string(in_.gcount()) +
                    " of 24 bytes)");
  }
  const uint32_t magic = LoadLe32(h);
  if (magic == kMagicMicro || magic == kMagicNano) {
    swapped_ = false;
  } else if (Swap32(magic) == kMagicMicro || Swap32(magic) == kMagicNano) {
    swapped_ = true;
  } else {
    throw PcapError(path + ": not a classic pcap file (magic 0x" + [magic] {
      char buf[9];
      std::snprintf(buf, sizeof buf, "%08x", magic);
      return std::string(buf);
    }() + "; pcapng is not supported)");
  }
  nanosecond_ = (swapped_ ? Swap32(magic) : magic) == kMagicNano;
  // Version: major u16 then minor u16, in the file's byte order.
  const uint16_t major = swapped_ ? Be16(h + 4) : LoadLe16(h + 4);
  if (major != 2) {
    throw PcapError(path + ": unsupported pcap version " + std::to_string(major));
  }
  snaplen_ = U32(h + 16);
  link_type_ = U32(h + 20) & 0x0FFFFFFFu;  // the top bits may carry FCS information
  offset_ = sizeof h;
}

uint32_t PcapReader::U32(const char* p) const {
  return swapped_ ? Swap32(LoadLe32(p)) : LoadLe32(p);
}

PcapReader::Status PcapReader::Next(PcapPacket* packet) {
  if (!message_.empty()) return Status::kTruncated;
  const std::string where = path_ + ": packet " + std::to_string(packets_read_) +
                            " at byte offset " + std::to_string(offset_);
  char h[16];
  in_.read(h, sizeof h);
  const std::streamsize got = in_.gcount();
  if (got == 0) return Status::kEnd;
  if (got != static_cast<std::streamsize>(sizeof h)) {
    message_ = where + ": the file ends inside the record header (" + std::to_string(got) +
               " of 16 bytes)";
    return Status::kTruncated;
  }
  const uint32_t sec = U32(h);
  const uint32_t frac = U32(h + 4);
  const uint32_t incl = U32(h + 8);
  const uint32_t orig = U32(h + 12);
  const uint32_t limit = std::max(snaplen_, kMaxRecordBytes);
  if (incl > limit) {
    message_ = where + ": captured length " + std::to_string(incl) + " exceeds the limit of " +
               std::to_string(limit) + " bytes";
    return Status::kCorrupt;
  }
  packet->data.resize(incl);
  in_.read(packet->data.data(), incl);
  if (in_.gcount() != static_cast<std::streamsize>(incl)) {
    message_ = where + ": the file ends inside the packet (" + std::to_string(in_.gcount()) +
               " of " + std::to_string(incl) + " bytes)";
    return Status::kTruncated;
  }
  packet->stamp_s = sec + frac * (nanosecond_ ? 1e-9 : 1e-6);
  packet->original_bytes = orig;
  offset_ += sizeof h + incl;
  ++packets_read_;
  return Status::kPacket;
}

PcapWriter::PcapWriter(const std::string& path, uint32_t link_type, uint32_t snaplen)
    : path_(path), out_(path, std::ios::binary | std::ios::trunc), snaplen_(snaplen) {
  if (!out_) throw PcapError(path + ": cannot create the capture");
  std::string h;
  AppendLe32(kMagicMicro, &h);
  AppendLe16(2, &h);
  AppendLe16(4, &h);
  AppendLe32(0, &h);  // thiszone
  AppendLe32(0, &h);  // sigfigs
  AppendLe32(snaplen, &h);
  AppendLe32(link_type, &h);
  out_.write(h.data(), static_cast<std::streamsize>(h.size()));
  if (!out_) throw PcapError(path + ": write error");
}

void PcapWriter::Write(double stamp_s, std::string_view data) {
  const double sec = std::floor(stamp_s);
  const uint32_t usec =
      static_cast<uint32_t>(std::min(999999.0, std::round((stamp_s - sec) * 1e6)));
  const uint32_t incl = static_cast<uint32_t>(std::min<std::size_t>(data.size(), snaplen_));
  std::string h;
  AppendLe32(static_cast<uint32_t>(sec), &h);
  AppendLe32(usec, &h);
  AppendLe32(incl, &h);
  AppendLe32(static_cast<uint32_t>(data.size()), &h);
  out_.write(h.data(), static_cast<std::streamsize>(h.size()));
  out_.write(data.data(), incl);
  if (!out_) throw PcapError(path_ + ": write error");
}

void PcapWriter::Close() {
  out_.close();
  if (!out_) throw PcapError(path_ + ": write error on close");
}

const char* ToString(UdpParseStatus s) {
  switch (s) {
    case UdpParseStatus::kOk:
      return "ok";
    case UdpParseStatus::kNotIpv4:
      return "not_ipv4";
    case UdpParseStatus::kNotUdp:
      return "not_udp";
    case UdpParseStatus::kFragment:
      return "ip_fragment";
    case UdpParseStatus::kTruncated:
      return "truncated";
    case UdpParseStatus::kUnsupportedLink:
      return "unsupported_link_type";
  }
  return "unknown";
}

UdpParseStatus ParseUdpPacket(std::string_view packet, uint32_t link_type, UdpDatagram* out) {
  std::size_t ip = 0;
  uint16_t ether_type = kEtherTypeIpv4;
  if (link_type == kLinkTypeEthernet) {
    if (packet.size() < 14) return UdpParseStatus::kTruncated;
    ip = 14;
    ether_type = Be16(packet.data() + 12);
    while (ether_type == kEtherTypeVlan || ether_type == kEtherTypeQinQ) {
      if (packet.size() < ip + 4) return UdpParseStatus::kTruncated;
      ether_type = Be16(packet.data() + ip + 2);
      ip += 4;
    }
  } else if (link_type == kLinkTypeLinuxSll) {
    if (packet.size() < 16) return UdpParseStatus::kTruncated;
    ether_type = Be16(packet.data() + 14);
    ip = 16;
  } else if (link_type != kLinkTypeRawIp) {
    return UdpParseStatus::kUnsupportedLink;
  }
  if (ether_type != kEtherTypeIpv4) return UdpParseStatus::kNotIpv4;
  if (packet.size() < ip + 20) return UdpParseStatus::kTruncated;
  const char* h = packet.data() + ip;
  if ((static_cast<uint8_t>(h[0]) >> 4) != 4) return UdpParseStatus::kNotIpv4;
  const std::size_t ihl = (static_cast<uint8_t>(h[0]) & 0x0F) * 4u;
  const std::size_t total = Be16(h + 2);
  if (ihl < 20 || total < ihl) return UdpParseStatus::kTruncated;
  if (packet.size() < ip + total) return UdpParseStatus::kTruncated;
  const uint16_t frag = Be16(h + 6);
  if ((frag & 0x2000) != 0 || (frag & 0x1FFF) != 0) return UdpParseStatus::kFragment;
  if (static_cast<uint8_t>(h[9]) != kIpProtoUdp) return UdpParseStatus::kNotUdp;
  if (total < ihl + 8) return UdpParseStatus::kTruncated;
  const char* u = h + ihl;
  const std::size_t udp_len = Be16(u + 4);
  if (udp_len < 8 || udp_len > total - ihl) return UdpParseStatus::kTruncated;
  out->src_ip = Be32(h + 12);
  out->dst_ip = Be32(h + 16);
  out->src_port = Be16(u);
  out->dst_port = Be16(u + 2);
  out->payload = packet.substr(ip + ihl + 8, udp_len - 8);
  return UdpParseStatus::kOk;
}

std::string BuildEthernetUdpPacket(uint32_t src_ip, uint32_t dst_ip, uint16_t src_port,
                                   uint16_t dst_port, std::string_view payload) {
  std::string p;
  p.reserve(42 + payload.size());
  p.append("\xff\xff\xff\xff\xff\xff", 6);  // destination MAC: broadcast, like a Velodyne
  p.append("\x60\x76\x88\x00\x00\x01", 6);  // source MAC
  PutBe16(kEtherTypeIpv4, &p);
  const std::size_t ip = p.size();
  p.push_back(0x45);  // IPv4, 20-byte header
  p.push_back(0);
  PutBe16(static_cast<uint16_t>(20 + 8 + payload.size()), &p);
  PutBe16(0, &p);       // identification
  PutBe16(0x4000, &p);  // don't fragment
  p.push_back(64);      // TTL
  p.push_back(static_cast<char>(kIpProtoUdp));
  PutBe16(0, &p);  // checksum, filled below
  PutBe32(src_ip, &p);
  PutBe32(dst_ip, &p);
  uint32_t sum = 0;
  for (std::size_t i = 0; i < 20; i += 2) sum += Be16(p.data() + ip + i);
  while (sum >> 16) sum = (sum & 0xFFFF) + (sum >> 16);
  const uint16_t checksum = static_cast<uint16_t>(~sum);
  p[ip + 10] = static_cast<char>(checksum >> 8);
  p[ip + 11] = static_cast<char>(checksum & 0xFF);
  PutBe16(src_port, &p);
  PutBe16(dst_port, &p);
  PutBe16(static_cast<uint16_t>(8 + payload.size()), &p);
  PutBe16(0, &p);  // no UDP checksum
  p.append(payload.data(), payload.size());
  return p;
}

}  // namespace roomex::io

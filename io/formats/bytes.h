// Little-endian integers in byte strings (wire formats, journals, pcap files), with no
// alignment needs. Header-only: the fuzz targets build without the rest of io/.
#pragma once

#include <cstdint>
#include <string>

namespace roomex::io {

inline uint16_t LoadLe16(const char* p) {
  const auto* u = reinterpret_cast<const unsigned char*>(p);
  return static_cast<uint16_t>(u[0] | (u[1] << 8));
}
inline uint32_t LoadLe32(const char* p) {
  const auto* u = reinterpret_cast<const unsigned char*>(p);
  return static_cast<uint32_t>(u[0]) | (static_cast<uint32_t>(u[1]) << 8) |
         (static_cast<uint32_t>(u[2]) << 16) | (static_cast<uint32_t>(u[3]) << 24);
}
inline uint64_t LoadLe64(const char* p) {
  return static_cast<uint64_t>(LoadLe32(p)) | (static_cast<uint64_t>(LoadLe32(p + 4)) << 32);
}
inline void AppendLe16(uint16_t v, std::string* out) {
  out->push_back(static_cast<char>(v & 0xFF));
  out->push_back(static_cast<char>(v >> 8));
}
inline void AppendLe32(uint32_t v, std::string* out) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
inline void AppendLe64(uint64_t v, std::string* out) {
  AppendLe32(static_cast<uint32_t>(v), out);
  AppendLe32(static_cast<uint32_t>(v >> 32), out);
}

}  // namespace roomex::io

// A minimal PNG writer for the tests' own floor plans (the test targets do not link
// OpenCV, which roomex_sim keeps private).
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

namespace roomex::test {

// An 8-bit grayscale PNG with uncompressed (stored) deflate blocks; rows top to bottom.
inline std::string EncodePng(int width, int height, const std::vector<std::uint8_t>& pixels) {
  std::uint32_t table[256];
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[n] = c;
  }
  auto be32 = [](std::string* s, std::uint32_t v) {
    for (int k = 3; k >= 0; --k) s->push_back(static_cast<char>((v >> (8 * k)) & 0xFF));
  };
  auto chunk = [&](std::string* png, const char* type, const std::string& data) {
    be32(png, static_cast<std::uint32_t>(data.size()));
    const std::string body = std::string(type, 4) + data;
    std::uint32_t crc = 0xFFFFFFFFu;
    for (unsigned char ch : body) crc = table[(crc ^ ch) & 0xFF] ^ (crc >> 8);
    *png += body;
    be32(png, crc ^ 0xFFFFFFFFu);
  };
  std::string raw;
  for (int r = 0; r < height; ++r) {
    raw.push_back('\0');  // filter type 0
    for (int c = 0; c < width; ++c) raw.push_back(static_cast<char>(pixels[r * width + c]));
  }
  std::string z = "\x78\x01";
  for (std::size_t pos = 0; pos < raw.size() || pos == 0;) {
    const std::size_t len = std::min<std::size_t>(65535, raw.size() - pos);
    const bool last = pos + len == raw.size();
    z.push_back(last ? '\x01' : '\x00');
    z.push_back(static_cast<char>(len & 0xFF));
    z.push_back(static_cast<char>(len >> 8));
    z.push_back(static_cast<char>(~len & 0xFF));
    z.push_back(static_cast<char>((~len >> 8) & 0xFF));
    z += raw.substr(pos, len);
    pos += len;
    if (last) break;
  }
  std::uint32_t a = 1, b = 0;
  for (unsigned char ch : raw) {
    a = (a + ch) % 65521;
    b = (b + a) % 65521;
  }
  be32(&z, (b << 16) | a);
  std::string ihdr;
  be32(&ihdr, static_cast<std::uint32_t>(width));
  be32(&ihdr, static_cast<std::uint32_t>(height));
  ihdr += std::string("\x08\x00\x00\x00\x00", 5);  // 8 bit, grayscale, no interlace
  std::string png = "\x89PNG\r\n\x1a\n";
  chunk(&png, "IHDR", ihdr);
  chunk(&png, "IDAT", z);
  chunk(&png, "IEND", "");
  return png;
}

}  // namespace roomex::test

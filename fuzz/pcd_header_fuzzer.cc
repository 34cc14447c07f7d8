// libFuzzer target for the PCD header parser and body decoders (io/pcd_header.h): the
// input is a whole file. A malformed file must end in a FormatError, never in a crash, a
// leak, an out-of-bounds access or an allocation beyond what the file's size allows.
// LZF is checked too: decompressing arbitrary bytes stays in bounds, and compressing
// then decompressing gives the input back.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <vector>

#include "io/formats/pcd_header.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace roomex::io;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const PcdHeader header = ParsePcdHeader(bytes, size, "fuzz.pcd");
    PcdPoints points;
    DecodePcdBody(header, bytes.substr(header.body_offset_bytes), "fuzz.pcd", &points);
    if (points.xyz.size() / 3 + points.dropped_nonfinite != header.points) std::abort();
  } catch (const roomex::FormatError&) {
  }

  std::vector<std::uint8_t> out(4096);
  std::size_t n = 0;
  LzfDecompress(data, size, out.data(), out.size(), &n);
  if (n > out.size()) std::abort();

  const std::vector<std::uint8_t> packed = LzfCompress(data, size);
  std::vector<std::uint8_t> back(size);
  if (LzfDecompress(packed.data(), packed.size(), back.data(), back.size(), &n) != LzfStatus::kOk ||
      n != size || (size > 0 && std::memcmp(back.data(), data, size) != 0))
    std::abort();
  return 0;
}

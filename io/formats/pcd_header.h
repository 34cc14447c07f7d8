// The PCD format without PCL: header parsing, validation against the file size, body
// decoding (ascii, binary, binary_compressed) and LZF. Only the C++ standard library, so
// that a fuzzer can build this file alone (fuzz/pcd_header_fuzzer.cc).
//
// Why not pcl::io::loadPCDFile: on malformed input the upstream reader crashes or
// overflows (a zero-byte file, WIDTH*HEIGHT beyond 32 bits, a binary_compressed body
// shorter than its stated size, a huge POINTS or COUNT). Here every number in the header
// is checked, with 64-bit arithmetic, against the file's real size BEFORE anything is
// allocated, and the decoders never read or write outside their buffers. The largest
// allocation a file can cause is bounded by its size (88 times it for binary_compressed,
// the most LZF can expand).
//
// Format (PCD v0.7): text lines "KEYWORD values..." (VERSION, FIELDS, SIZE, TYPE, COUNT,
// WIDTH, HEIGHT, VIEWPOINT, POINTS, DATA), '#' comments; DATA is the last header line and
// the body starts right after its newline. ascii: one point per line. binary: records of
// all fields in header order (host byte order: little-endian). binary_compressed: uint32
// compressed size, uint32 uncompressed size, then LZF data that decompresses to the fields
// in structure-of-arrays order (all x, then all y, ...), padding fields "_" left out.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace roomex {

// A file that breaks its format. what() starts with the file and names the field, e.g.
// "scans/scan_000003.pcd: header field WIDTH*HEIGHT = 8589934592 overflows 32 bits".
class FormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace io {

// The header must end (DATA line included) within this many bytes of the file start.
constexpr std::size_t kPcdMaxHeaderBytes = 65536;
// How many leading bytes ParsePcdHeader needs: the header plus the 8 size bytes of a
// binary_compressed body.
constexpr std::size_t kPcdHeadBytes = kPcdMaxHeaderBytes + 8;

enum class PcdDataFormat { kAscii, kBinary, kBinaryCompressed };
const char* ToString(PcdDataFormat format);  // "ascii", "binary", "binary_compressed"

struct PcdField {
  std::string name;
  char type = 'F';                 // 'F' floating point, 'I' signed, 'U' unsigned integer
  std::uint32_t size_bytes = 4;    // bytes of one element: 1, 2, 4 or 8 (F: 4 or 8)
  std::uint32_t count = 1;         // elements per point
  std::uint64_t offset_bytes = 0;  // offset of the field in a binary point record
  std::uint64_t value_index = 0;   // index of its first value on an ascii line
  std::uint64_t bytes() const { return std::uint64_t{size_bytes} * count; }
};

struct PcdHeader {
  std::string version;                          // as written, e.g. "0.7"; may be empty
  std::vector<PcdField> fields;
  std::uint32_t width = 0;
  std::uint32_t height = 1;
  std::uint64_t points = 0;                     // WIDTH*HEIGHT (= POINTS when given)
  bool has_viewpoint = false;                   // a VIEWPOINT line was present
  double viewpoint[7] = {0, 0, 0, 1, 0, 0, 0};  // tx ty tz qw qx qy qz (T_world_sensor)
  PcdDataFormat data = PcdDataFormat::kAscii;
  std::uint64_t file_bytes = 0;                 // size of the whole file
  std::uint64_t body_offset_bytes = 0;          // the body starts here
  int body_first_line = 0;                      // 1-based line number of the first body line
  std::uint64_t point_bytes = 0;                // one binary record, all fields
  std::uint64_t values_per_point = 0;           // numbers on one ascii line
  std::uint32_t compressed_bytes = 0;           // binary_compressed: stored sizes
  std::uint32_t uncompressed_bytes = 0;
  int xyz_field[3] = {-1, -1, -1};              // indices of x, y, z in `fields`
  std::uint64_t body_bytes() const { return file_bytes - body_offset_bytes; }
};

// Parses and validates the header. `head` holds the file's first bytes: at least
// min(file_bytes, kPcdHeadBytes) of them (the whole file is fine). Every header number is
// checked against `file_bytes`: a body that cannot hold POINTS points is an error here,
// before anything is allocated. Throws FormatError("<name>: ...") naming the field.
PcdHeader ParsePcdHeader(std::string_view head, std::uint64_t file_bytes,
                         const std::string& name);

// Points decoded from a body: finite x y z only; NaN or infinite points are counted.
struct PcdPoints {
  std::vector<float> xyz;              // x0 y0 z0 x1 y1 z1 ...
  std::uint64_t dropped_nonfinite = 0;
};

// Decodes the body (`body` = the file's bytes from header.body_offset_bytes to its end)
// into `out`. Throws FormatError naming the file, and the line and field for ascii.
void DecodePcdBody(const PcdHeader& header, std::string_view body, const std::string& name,
                   PcdPoints* out);

// Text helpers shared by the readers of text formats (PCD ascii, PLY ascii, pose files).
// A whole token as a double ("nan", "inf" included; a leading '+' allowed), independent of
// the locale; false if it is not a number or is out of the range of double.
bool ParseNumberToken(std::string_view token, double* value);
// The blank-separated (space, tab, CR) tokens of one line.
std::vector<std::string_view> SplitBlanks(std::string_view line);
// A token as it can be shown in a message: quoted, at most 40 characters, unprintable
// characters as '?'.
std::string QuoteToken(std::string_view token);

// LZF (the liblzf format PCL uses). Decompression is bounds-checked on both buffers.
enum class LzfStatus {
  kOk,
  kOutputFull,         // the data expands beyond out_capacity
  kTruncatedInput,     // a literal run or back-reference is cut off by the end of the input
  kBadBackReference,   // a back-reference points before the start of the output
};
LzfStatus LzfDecompress(const std::uint8_t* in, std::size_t in_bytes, std::uint8_t* out,
                        std::size_t out_capacity, std::size_t* out_bytes);
// Greedy LZF compression; never fails (incompressible input grows by 1/32).
std::vector<std::uint8_t> LzfCompress(const std::uint8_t* in, std::size_t in_bytes);

}  // namespace io
}  // namespace roomex

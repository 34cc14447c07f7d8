#include "io/formats/pcd_header.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <sstream>

namespace roomex::io {
namespace {

constexpr std::uint64_t kMaxU32 = std::numeric_limits<std::uint32_t>::max();
// One LZF back-reference (3 bytes) produces at most 264 bytes.
constexpr std::uint64_t kLzfMaxExpansion = 88;

[[noreturn]] void Fail(const std::string& name, const std::string& message) {
  throw FormatError(name + ": " + message);
}

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

enum class UintParse { kOk, kNotANumber, kNegative, kOverflow };

UintParse ParseUint(std::string_view s, std::uint64_t max, std::uint64_t* value) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  if (!s.empty() && s[0] == '-') return UintParse::kNegative;
  if (s.empty()) return UintParse::kNotANumber;
  std::uint64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return UintParse::kNotANumber;
    const std::uint64_t d = static_cast<std::uint64_t>(c - '0');
    if (v > (max - d) / 10) return UintParse::kOverflow;
    v = v * 10 + d;
  }
  *value = v;
  return UintParse::kOk;
}

// a * b, or false when it overflows 64 bits.
bool MulU64(std::uint64_t a, std::uint64_t b, std::uint64_t* out) {
  if (a != 0 && b > std::numeric_limits<std::uint64_t>::max() / a) return false;
  *out = a * b;
  return true;
}

double ReadValue(char type, std::uint32_t size, const unsigned char* p) {
  switch (type) {
    case 'F':
      if (size == 4) { float v; std::memcpy(&v, p, 4); return v; }
      { double v; std::memcpy(&v, p, 8); return v; }
    case 'I':
      switch (size) {
        case 1: { std::int8_t v; std::memcpy(&v, p, 1); return v; }
        case 2: { std::int16_t v; std::memcpy(&v, p, 2); return v; }
        case 4: { std::int32_t v; std::memcpy(&v, p, 4); return v; }
        default: { std::int64_t v; std::memcpy(&v, p, 8); return static_cast<double>(v); }
      }
    default:
      switch (size) {
        case 1: return p[0];
        case 2: { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
        case 4: { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
        default: { std::uint64_t v; std::memcpy(&v, p, 8); return static_cast<double>(v); }
      }
  }
}

void AddPoint(double x, double y, double z, PcdPoints* out) {
  const float fx = static_cast<float>(x), fy = static_cast<float>(y), fz = static_cast<float>(z);
  if (!std::isfinite(fx) || !std::isfinite(fy) || !std::isfinite(fz)) {
    ++out->dropped_nonfinite;
    return;
  }
  out->xyz.push_back(fx);
  out->xyz.push_back(fy);
  out->xyz.push_back(fz);
}

// The raw header lines, one slot per keyword; validated together once DATA is seen.
struct RawHeader {
  std::vector<std::string_view> fields, size, type, count, width, height, viewpoint, points,
      data, version;
  bool has[10] = {};
  int line[10] = {};
};

const char* const kKeywords[10] = {"FIELDS", "SIZE",  "TYPE",   "COUNT", "WIDTH",
                                   "HEIGHT", "VIEWPOINT", "POINTS", "DATA", "VERSION"};

std::vector<std::string_view>* Slot(RawHeader* raw, int k) {
  std::vector<std::string_view>* slots[10] = {&raw->fields, &raw->size,      &raw->type,
                                              &raw->count,  &raw->width,     &raw->height,
                                              &raw->viewpoint, &raw->points, &raw->data,
                                              &raw->version};
  return slots[k];
}

// One unsigned header value: `what` names it in messages ("SIZE value '-4' of field x").
std::uint64_t HeaderUint(const std::string& name, const std::string& field, std::string_view tok,
                         std::uint64_t max, const std::string& of) {
  std::uint64_t v = 0;
  switch (ParseUint(tok, max, &v)) {
    case UintParse::kOk:
      return v;
    case UintParse::kOverflow:
      Fail(name, "header field " + field + " value " + QuoteToken(tok) + of + " overflows " +
                     (max == kMaxU32 ? "32" : "64") + " bits");
    case UintParse::kNegative:
      Fail(name, "header field " + field + " value " + QuoteToken(tok) + of + " is negative");
    default:
      Fail(name, "header field " + field + " value " + QuoteToken(tok) + of + " is not an integer");
  }
}

std::uint32_t SingleU32(const std::string& name, const std::string& field,
                        const std::vector<std::string_view>& toks) {
  if (toks.size() != 1)
    Fail(name, "header field " + field + " needs one value, has " + std::to_string(toks.size()));
  return static_cast<std::uint32_t>(HeaderUint(name, field, toks[0], kMaxU32, ""));
}

void ValidateFields(const std::string& name, const RawHeader& raw, PcdHeader* h) {
  for (int k : {0, 1, 2})
    if (!raw.has[k]) Fail(name, std::string("header field ") + kKeywords[k] + " is missing");
  const std::size_t n = raw.fields.size();
  if (n == 0) Fail(name, "header field FIELDS has no names");
  auto same_count = [&](const std::vector<std::string_view>& v, const char* what) {
    if (v.size() != n)
      Fail(name, std::string("header field ") + what + " has " + std::to_string(v.size()) +
                     " values for " + std::to_string(n) + " FIELDS");
  };
  same_count(raw.size, "SIZE");
  same_count(raw.type, "TYPE");
  if (raw.has[3]) same_count(raw.count, "COUNT");
  h->fields.resize(n);
  std::uint64_t offset = 0, values = 0;
  for (std::size_t i = 0; i < n; ++i) {
    PcdField& f = h->fields[i];
    f.name = std::string(raw.fields[i]);
    const std::string of = " of field " + QuoteToken(f.name);
    for (std::size_t j = 0; j < i; ++j)
      if (f.name != "_" && h->fields[j].name == f.name)
        Fail(name, "header field FIELDS names " + QuoteToken(f.name) + " twice");
    const std::uint64_t size = HeaderUint(name, "SIZE", raw.size[i], kMaxU32, of);
    if (size == 0) Fail(name, "header field SIZE value 0" + of + " is not positive");
    if (raw.type[i].size() != 1 || std::string_view("FIU").find(raw.type[i][0]) == std::string_view::npos)
      Fail(name, "header field TYPE value " + QuoteToken(raw.type[i]) + of + " is not F, I or U");
    f.type = raw.type[i][0];
    const bool ok = f.type == 'F' ? (size == 4 || size == 8)
                                  : (size == 1 || size == 2 || size == 4 || size == 8);
    if (!ok)
      Fail(name, "header fields TYPE " + std::string(1, f.type) + " and SIZE " +
                     std::to_string(size) + of + " do not match (F: 4 or 8; I, U: 1, 2, 4 or 8)");
    f.size_bytes = static_cast<std::uint32_t>(size);
    f.count = raw.has[3] ? static_cast<std::uint32_t>(HeaderUint(name, "COUNT", raw.count[i], kMaxU32, of)) : 1;
    if (f.count == 0) Fail(name, "header field COUNT value 0" + of + " is not positive");
    f.offset_bytes = offset;
    f.value_index = values;
    offset += f.bytes();   // at most 2^35 per field and 2^15 fields: no 64-bit overflow
    values += f.count;
  }
  if (offset > kMaxU32)
    Fail(name, "header fields SIZE*COUNT: one point takes " + std::to_string(offset) +
                   " bytes, which overflows 32 bits");
  h->point_bytes = offset;
  h->values_per_point = values;
  const char* const xyz[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    for (std::size_t i = 0; i < n; ++i)
      if (h->fields[i].name == xyz[a]) h->xyz_field[a] = static_cast<int>(i);
    if (h->xyz_field[a] < 0) Fail(name, std::string("header field FIELDS has no ") + xyz[a]);
    if (h->fields[h->xyz_field[a]].count != 1)
      Fail(name, std::string("header field COUNT of field ") + xyz[a] + " is " +
                     std::to_string(h->fields[h->xyz_field[a]].count) + ", expected 1");
  }
}

void ValidateSizes(const std::string& name, const RawHeader& raw, std::string_view head,
                   PcdHeader* h) {
  if (!raw.has[4]) Fail(name, "header field WIDTH is missing");
  h->width = SingleU32(name, "WIDTH", raw.width);
  h->height = raw.has[5] ? SingleU32(name, "HEIGHT", raw.height) : 1;
  const std::uint64_t wh = std::uint64_t{h->width} * h->height;  // < 2^64
  if (wh > kMaxU32)
    Fail(name, "header field WIDTH*HEIGHT = " + std::to_string(wh) + " overflows 32 bits");
  h->points = wh;
  if (raw.has[7]) {
    if (raw.points.size() != 1)
      Fail(name, "header field POINTS needs one value, has " + std::to_string(raw.points.size()));
    const std::uint64_t p = HeaderUint(name, "POINTS", raw.points[0],
                                       std::numeric_limits<std::uint64_t>::max(), "");
    if (p != wh)
      Fail(name, "header field POINTS = " + std::to_string(p) + " does not match WIDTH*HEIGHT = " +
                     std::to_string(wh));
  }
  const std::uint64_t body = h->body_bytes();
  const std::string points = "header field POINTS = " + std::to_string(h->points);
  if (h->data == PcdDataFormat::kBinary) {
    std::uint64_t need = 0;
    if (!MulU64(h->points, h->point_bytes, &need) || need > body)
      Fail(name, points + " needs " + (need ? std::to_string(need) : std::string("more than 2^64")) +
                     " bytes of binary data (" + std::to_string(h->point_bytes) +
                     " a point) but " + std::to_string(body) + " follow the header (truncated)");
  } else if (h->data == PcdDataFormat::kAscii) {
    // Each value takes at least one character and one separator.
    std::uint64_t values = 0, need = 0;
    if (h->points > 0 &&
        (!MulU64(h->points, h->values_per_point, &values) || !MulU64(values, 2, &need) ||
         need - 1 > body))
      Fail(name, points + " cannot fit in the " + std::to_string(body) +
                     " bytes after the header: ascii needs at least 2 bytes a value (truncated)");
  } else {
    std::uint64_t record = 0;
    for (const PcdField& f : h->fields)
      if (f.name != "_") record += f.bytes();
    std::uint64_t expected = 0;
    if (!MulU64(h->points, record, &expected) || expected > kMaxU32)
      Fail(name, points + " of " + std::to_string(record) +
                     " bytes overflows the 32-bit sizes of a binary_compressed body");
    if (h->points == 0 && body < 8) return;  // an empty cloud may omit the size prefix
    if (body < 8)
      Fail(name, "binary_compressed body has " + std::to_string(body) +
                     " bytes, less than its 8-byte size prefix (truncated)");
    const std::size_t at = static_cast<std::size_t>(h->body_offset_bytes);
    std::memcpy(&h->compressed_bytes, head.data() + at, 4);
    std::memcpy(&h->uncompressed_bytes, head.data() + at + 4, 4);
    if (h->uncompressed_bytes < expected)
      Fail(name, "binary_compressed stored uncompressed size " +
                     std::to_string(h->uncompressed_bytes) + " is too small: " + points +
                     " need " + std::to_string(expected) + " bytes");
    if (h->uncompressed_bytes > expected)
      Fail(name, "binary_compressed stored uncompressed size " +
                     std::to_string(h->uncompressed_bytes) + " does not match " + points +
                     " (" + std::to_string(expected) + " bytes)");
    if (h->compressed_bytes > body - 8)
      Fail(name, "binary_compressed stored compressed size " + std::to_string(h->compressed_bytes) +
                     " exceeds the " + std::to_string(body - 8) +
                     " bytes after the size prefix (truncated)");
    if (std::uint64_t{h->uncompressed_bytes} > kLzfMaxExpansion * h->compressed_bytes)
      Fail(name, "binary_compressed stored compressed size " + std::to_string(h->compressed_bytes) +
                     " is too small: LZF cannot expand it to " +
                     std::to_string(h->uncompressed_bytes) + " bytes");
  }
}

void ValidateViewpoint(const std::string& name, const RawHeader& raw, PcdHeader* h) {
  if (!raw.has[6]) return;
  if (raw.viewpoint.size() != 7)
    Fail(name, "header field VIEWPOINT needs 7 values (tx ty tz qw qx qy qz), has " +
                   std::to_string(raw.viewpoint.size()));
  for (int i = 0; i < 7; ++i)
    if (!ParseNumberToken(raw.viewpoint[i], &h->viewpoint[i]) || !std::isfinite(h->viewpoint[i]))
      Fail(name, "header field VIEWPOINT value " + QuoteToken(raw.viewpoint[i]) +
                     " is not a finite number");
  const double* q = h->viewpoint + 3;
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (std::abs(norm - 1.0) > 1e-3) {
    std::ostringstream os;
    os << "header field VIEWPOINT: quaternion (qw qx qy qz) has norm " << norm << ", not 1";
    Fail(name, os.str());
  }
  h->has_viewpoint = true;
}

}  // namespace

bool ParseNumberToken(std::string_view s, double* value) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), *value);
  return ec == std::errc() && ptr == s.data() + s.size();
}

std::vector<std::string_view> SplitBlanks(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsBlank(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !IsBlank(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

std::string QuoteToken(std::string_view s) {
  std::string out = "'";
  for (std::size_t i = 0; i < s.size() && i < 40; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    out += (c >= 32 && c < 127) ? static_cast<char>(c) : '?';
  }
  if (s.size() > 40) out += "...";
  return out + "'";
}

const char* ToString(PcdDataFormat format) {
  switch (format) {
    case PcdDataFormat::kAscii: return "ascii";
    case PcdDataFormat::kBinary: return "binary";
    case PcdDataFormat::kBinaryCompressed: return "binary_compressed";
  }
  return "?";
}

PcdHeader ParsePcdHeader(std::string_view head, std::uint64_t file_bytes, const std::string& name) {
  if (file_bytes == 0) Fail(name, "empty file (0 bytes), not a PCD");
  if (head.size() > file_bytes ||
      head.size() < std::min<std::uint64_t>(file_bytes, kPcdHeadBytes))
    throw std::invalid_argument("ParsePcdHeader: head must hold the first min(file, " +
                                std::to_string(kPcdHeadBytes) + ") bytes of " + name);
  PcdHeader h;
  h.file_bytes = file_bytes;
  RawHeader raw;
  const std::string_view text = head.substr(0, std::min(head.size(), kPcdMaxHeaderBytes));
  std::size_t pos = 0;
  int line_no = 0;
  bool done = false;
  while (!done) {
    if (pos >= text.size())
      Fail(name, text.size() >= kPcdMaxHeaderBytes
                     ? "no DATA line within the first " + std::to_string(kPcdMaxHeaderBytes) + " bytes"
                     : std::string("header ends without a DATA line"));
    std::size_t end = text.find('\n', pos);
    std::size_t next = end + 1;
    if (end == std::string_view::npos) {
      // The last line of a file may lack its newline (an empty cloud's DATA line).
      if (text.size() < file_bytes)
        Fail(name, "no DATA line within the first " + std::to_string(kPcdMaxHeaderBytes) + " bytes");
      end = next = text.size();
    }
    ++line_no;
    const std::string_view line = text.substr(pos, end - pos);
    pos = next;
    const std::vector<std::string_view> toks = SplitBlanks(line);
    if (toks.empty() || toks[0][0] == '#') continue;
    int k = 0;
    while (k < 10 && toks[0] != kKeywords[k]) ++k;
    if (k == 10)
      Fail(name, "header line " + std::to_string(line_no) + ": unknown keyword " + QuoteToken(toks[0]));
    if (raw.has[k])
      Fail(name, std::string("header field ") + kKeywords[k] + " appears twice (lines " +
                     std::to_string(raw.line[k]) + " and " + std::to_string(line_no) + ")");
    raw.has[k] = true;
    raw.line[k] = line_no;
    Slot(&raw, k)->assign(toks.begin() + 1, toks.end());
    if (k == 8) done = true;
  }
  h.body_offset_bytes = pos;
  h.body_first_line = line_no + 1;
  if (raw.data.empty())
    Fail(name, "header field DATA has no format (ascii, binary or binary_compressed)");
  if (raw.data.size() > 1) Fail(name, "header field DATA has more than one value");
  if (raw.data[0] == "ascii") h.data = PcdDataFormat::kAscii;
  else if (raw.data[0] == "binary") h.data = PcdDataFormat::kBinary;
  else if (raw.data[0] == "binary_compressed") h.data = PcdDataFormat::kBinaryCompressed;
  else
    Fail(name, "header field DATA: unknown format " + QuoteToken(raw.data[0]) +
                   " (ascii, binary or binary_compressed)");
  if (!raw.version.empty()) h.version = std::string(raw.version[0]);
  ValidateFields(name, raw, &h);
  ValidateViewpoint(name, raw, &h);
  ValidateSizes(name, raw, head, &h);
  return h;
}

namespace {

void DecodeAscii(const PcdHeader& h, std::string_view body, const std::string& name,
                 PcdPoints* out) {
  const std::size_t x = h.fields[h.xyz_field[0]].value_index;
  const std::size_t y = h.fields[h.xyz_field[1]].value_index;
  const std::size_t z = h.fields[h.xyz_field[2]].value_index;
  auto field_of = [&](std::uint64_t value) -> const std::string& {
    auto it = std::upper_bound(h.fields.begin(), h.fields.end(), value,
                               [](std::uint64_t v, const PcdField& f) { return v < f.value_index; });
    return std::prev(it)->name;
  };
  std::uint64_t point = 0;
  int line_no = h.body_first_line - 1;
  std::size_t pos = 0;
  while (pos < body.size()) {
    std::size_t end = body.find('\n', pos);
    if (end == std::string_view::npos) end = body.size();
    const std::string_view line = body.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    auto where = [&line_no] { return "line " + std::to_string(line_no) + ": "; };
    std::uint64_t k = 0;
    double v[3] = {0, 0, 0};
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && IsBlank(line[i])) ++i;
      const std::size_t start = i;
      while (i < line.size() && !IsBlank(line[i])) ++i;
      if (i == start) break;
      if (k == 0 && point == h.points)
        Fail(name, where() + "more points than POINTS = " + std::to_string(h.points));
      if (k >= h.values_per_point)
        Fail(name, where() + "more than the " + std::to_string(h.values_per_point) +
                       " values a point has");
      const std::string_view tok = line.substr(start, i - start);
      double value = 0;
      if (!ParseNumberToken(tok, &value))
        Fail(name, where() + "value " + QuoteToken(tok) + " of field " + field_of(k) +
                       " is not a number");
      if (k == x) v[0] = value;
      if (k == y) v[1] = value;
      if (k == z) v[2] = value;
      ++k;
    }
    if (k == 0) continue;  // a blank line
    if (k < h.values_per_point)
      Fail(name, where() + std::to_string(k) + " values, a point has " +
                     std::to_string(h.values_per_point));
    AddPoint(v[0], v[1], v[2], out);
    ++point;
  }
  if (point < h.points)
    Fail(name, "body ends after " + std::to_string(point) + " of POINTS = " +
                   std::to_string(h.points) + " points (truncated)");
}

// Decodes n records; value a of point i is at base[a] + i * stride[a].
void DecodeRecords(const PcdHeader& h, const unsigned char* data, const std::uint64_t base[3],
                   const std::uint64_t stride[3], PcdPoints* out) {
  const PcdField* f[3] = {&h.fields[h.xyz_field[0]], &h.fields[h.xyz_field[1]],
                          &h.fields[h.xyz_field[2]]};
  for (std::uint64_t i = 0; i < h.points; ++i) {
    double v[3];
    for (int a = 0; a < 3; ++a) v[a] = ReadValue(f[a]->type, f[a]->size_bytes, data + base[a] + i * stride[a]);
    AddPoint(v[0], v[1], v[2], out);
  }
}

}  // namespace

void DecodePcdBody(const PcdHeader& h, std::string_view body, const std::string& name,
                   PcdPoints* out) {
  out->xyz.clear();
  out->dropped_nonfinite = 0;
  if (body.size() != h.body_bytes())
    throw std::invalid_argument("DecodePcdBody: body of " + name + " has " +
                                std::to_string(body.size()) + " bytes, header says " +
                                std::to_string(h.body_bytes()));
  if (h.data == PcdDataFormat::kAscii) {
    // The header check bounds POINTS by the body size, so this reserve is bounded too.
    out->xyz.reserve(static_cast<std::size_t>(h.points) * 3);
    DecodeAscii(h, body, name, out);
    return;
  }
  if (h.points == 0) return;
  out->xyz.reserve(static_cast<std::size_t>(h.points) * 3);
  const auto* bytes = reinterpret_cast<const unsigned char*>(body.data());
  std::uint64_t base[3], stride[3];
  if (h.data == PcdDataFormat::kBinary) {
    for (int a = 0; a < 3; ++a) {
      base[a] = h.fields[h.xyz_field[a]].offset_bytes;
      stride[a] = h.point_bytes;
    }
    DecodeRecords(h, bytes, base, stride, out);
    return;
  }
  // binary_compressed: sizes were checked by ParsePcdHeader.
  std::vector<std::uint8_t> raw(h.uncompressed_bytes);
  std::size_t got = 0;
  const LzfStatus status = LzfDecompress(bytes + 8, h.compressed_bytes, raw.data(), raw.size(), &got);
  if (status != LzfStatus::kOk || got != raw.size()) {
    const char* why = status == LzfStatus::kOutputFull       ? "expands beyond"
                      : status == LzfStatus::kTruncatedInput ? "is cut off before"
                      : status == LzfStatus::kBadBackReference
                          ? "has a back-reference before its start, short of"
                          : "decompresses short of";
    Fail(name, std::string("binary_compressed LZF data ") + why + " the stored uncompressed size " +
                   std::to_string(h.uncompressed_bytes) + " (corrupt)");
  }
  // Structure of arrays: each field's block holds all points; padding fields "_" are absent.
  std::uint64_t block = 0;
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    const PcdField& f = h.fields[i];
    if (f.name == "_") continue;
    for (int a = 0; a < 3; ++a)
      if (static_cast<int>(i) == h.xyz_field[a]) {
        base[a] = block;
        stride[a] = f.bytes();
      }
    block += h.points * f.bytes();
  }
  DecodeRecords(h, raw.data(), base, stride, out);
}

LzfStatus LzfDecompress(const std::uint8_t* in, std::size_t in_bytes, std::uint8_t* out,
                        std::size_t out_capacity, std::size_t* out_bytes) {
  std::size_t ip = 0, op = 0;
  LzfStatus status = LzfStatus::kOk;
  while (ip < in_bytes) {
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {  // a literal run of ctrl + 1 bytes
      const std::size_t len = ctrl + 1;
      if (len > in_bytes - ip) { status = LzfStatus::kTruncatedInput; break; }
      if (len > out_capacity - op) { status = LzfStatus::kOutputFull; break; }
      std::memcpy(out + op, in + ip, len);
      ip += len;
      op += len;
      continue;
    }
    // A back-reference: length (ctrl >> 5) + 2, with an extra byte when it is 7 + 2 or more.
    std::size_t len = ctrl >> 5;
    if (len == 7) {
      if (ip >= in_bytes) { status = LzfStatus::kTruncatedInput; break; }
      len += in[ip++];
    }
    if (ip >= in_bytes) { status = LzfStatus::kTruncatedInput; break; }
    const std::size_t back = (static_cast<std::size_t>(ctrl & 0x1f) << 8) + in[ip++] + 1;
    if (back > op) { status = LzfStatus::kBadBackReference; break; }
    len += 2;
    if (len > out_capacity - op) { status = LzfStatus::kOutputFull; break; }
    const std::size_t ref = op - back;
    for (std::size_t k = 0; k < len; ++k) out[op + k] = out[ref + k];  // may overlap
    op += len;
  }
  *out_bytes = op;
  return status;
}

std::vector<std::uint8_t> LzfCompress(const std::uint8_t* in, std::size_t n) {
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  constexpr std::size_t kMaxOffset = 1 << 13, kMaxMatch = 264, kMaxLiterals = 32;
  // Hash table of recent positions: 2^14 entries, fewer for small inputs.
  int hash_bits = 8;
  while (hash_bits < 14 && (std::size_t{1} << hash_bits) < n) ++hash_bits;
  std::vector<std::size_t> table(std::size_t{1} << hash_bits, kNone);
  std::vector<std::uint8_t> out;
  out.reserve(n + n / kMaxLiterals + 2);
  std::size_t ctrl = 0, literals = 0;  // position of the open literal run's control byte
  out.push_back(0);
  std::size_t ip = 0;
  while (ip < n) {
    if (ip + 2 < n) {
      const std::uint32_t key = (std::uint32_t{in[ip]} << 16) | (std::uint32_t{in[ip + 1]} << 8) | in[ip + 2];
      const std::size_t h = (key * 2654435761u) >> (32 - hash_bits);
      const std::size_t ref = table[h];
      table[h] = ip;
      if (ref != kNone && ip - ref - 1 < kMaxOffset && std::memcmp(in + ref, in + ip, 3) == 0) {
        const std::size_t max_len = std::min(kMaxMatch, n - ip);
        std::size_t len = 3;
        while (len < max_len && in[ref + len] == in[ip + len]) ++len;
        if (literals > 0) out[ctrl] = static_cast<std::uint8_t>(literals - 1);
        else out.pop_back();  // the run's control byte was the last byte
        const std::size_t off = ip - ref - 1, l = len - 2;
        if (l < 7) {
          out.push_back(static_cast<std::uint8_t>((off >> 8) + (l << 5)));
        } else {
          out.push_back(static_cast<std::uint8_t>((off >> 8) + (7 << 5)));
          out.push_back(static_cast<std::uint8_t>(l - 7));
        }
        out.push_back(static_cast<std::uint8_t>(off & 0xff));
        ctrl = out.size();
        out.push_back(0);
        literals = 0;
        ip += len;
        continue;
      }
    }
    out.push_back(in[ip++]);
    if (++literals == kMaxLiterals) {
      out[ctrl] = static_cast<std::uint8_t>(kMaxLiterals - 1);
      ctrl = out.size();
      out.push_back(0);
      literals = 0;
    }
  }
  if (literals > 0) out[ctrl] = static_cast<std::uint8_t>(literals - 1);
  else out.pop_back();
  return out;
}

}  // namespace roomex::io

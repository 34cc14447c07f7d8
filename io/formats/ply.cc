#include "io/formats/ply.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>
#include <vector>

#include "io/formats/atomic_file.h"

namespace roomex::io {
namespace {

constexpr std::size_t kMaxHeaderBytes = 65536;

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyType {
  char kind = 'F';  // 'F' floating point, 'I' signed, 'U' unsigned integer
  int bytes = 4;
};

struct PlyProperty {
  std::string name;
  PlyType type;           // of the value, or of the list items
  bool is_list = false;
  PlyType count_type;     // lists: type of the item count
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;
};

[[noreturn]] void Fail(const std::string& path, const std::string& message) {
  throw FormatError(path + ": " + message);
}

bool ParseType(std::string_view s, PlyType* t) {
  static const struct { const char* name; char kind; int bytes; } kTypes[] = {
      {"char", 'I', 1},   {"int8", 'I', 1},    {"uchar", 'U', 1},  {"uint8", 'U', 1},
      {"short", 'I', 2},  {"int16", 'I', 2},   {"ushort", 'U', 2}, {"uint16", 'U', 2},
      {"int", 'I', 4},    {"int32", 'I', 4},   {"uint", 'U', 4},   {"uint32", 'U', 4},
      {"float", 'F', 4},  {"float32", 'F', 4}, {"double", 'F', 8}, {"float64", 'F', 8}};
  for (const auto& k : kTypes)
    if (s == k.name) {
      *t = {k.kind, k.bytes};
      return true;
    }
  return false;
}

PlyHeader ParseHeader(std::string_view head, const std::string& path) {
  PlyHeader h;
  std::size_t pos = 0;
  int line_no = 0;
  bool have_format = false;
  while (true) {
    const std::size_t end = head.find('\n', pos);
    if (end == std::string_view::npos)
      Fail(path, head.size() >= kMaxHeaderBytes
                     ? "header: no end_header within the first " + std::to_string(kMaxHeaderBytes) + " bytes"
                     : std::string("header: no end_header (truncated)"));
    const std::string_view line = head.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    const std::vector<std::string_view> w = SplitBlanks(line);
    const std::string at = "header line " + std::to_string(line_no) + ": ";
    if (line_no == 1) {
      if (w.size() != 1 || w[0] != "ply") Fail(path, "header: the first line is not 'ply'");
      continue;
    }
    if (w.empty()) continue;
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") break;
    if (w[0] == "format") {
      if (w.size() != 3) Fail(path, at + "format needs a name and a version");
      if (w[1] == "ascii") h.format = PlyFormat::kAscii;
      else if (w[1] == "binary_little_endian") h.format = PlyFormat::kBinaryLittleEndian;
      else if (w[1] == "binary_big_endian") h.format = PlyFormat::kBinaryBigEndian;
      else Fail(path, at + "unknown format " + QuoteToken(w[1]));
      have_format = true;
    } else if (w[0] == "element") {
      PlyElement e;
      if (w.size() != 3) Fail(path, at + "element needs a name and a count");
      e.name = std::string(w[1]);
      const auto [ptr, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (ec != std::errc() || ptr != w[2].data() + w[2].size())
        Fail(path, at + "element " + e.name + " count " + QuoteToken(w[2]) +
                       " is not a non-negative 64-bit integer");
      h.elements.push_back(e);
    } else if (w[0] == "property") {
      if (h.elements.empty()) Fail(path, at + "property before any element");
      PlyProperty p;
      if (w.size() == 5 && w[1] == "list") {
        p.is_list = true;
        if (!ParseType(w[2], &p.count_type) || p.count_type.kind == 'F')
          Fail(path, at + "list count type " + QuoteToken(w[2]) + " is not an integer type");
        if (!ParseType(w[3], &p.type)) Fail(path, at + "unknown property type " + QuoteToken(w[3]));
        p.name = std::string(w[4]);
      } else if (w.size() == 3) {
        if (!ParseType(w[1], &p.type)) Fail(path, at + "unknown property type " + QuoteToken(w[1]));
        p.name = std::string(w[2]);
      } else {
        Fail(path, at + "property needs 'TYPE NAME' or 'list COUNT_TYPE TYPE NAME'");
      }
      h.elements.back().properties.push_back(p);
    } else {
      Fail(path, at + "unknown keyword " + QuoteToken(w[0]));
    }
  }
  if (!have_format) Fail(path, "header: no format line");
  h.body_offset = pos;
  return h;
}

// Reads one binary value; `swap` for big-endian data.
double ReadBinary(const PlyType& t, const unsigned char* p, bool swap) {
  unsigned char b[8];
  for (int i = 0; i < t.bytes; ++i) b[i] = swap ? p[t.bytes - 1 - i] : p[i];
  if (t.kind == 'F') {
    if (t.bytes == 4) { float v; std::memcpy(&v, b, 4); return v; }
    double v; std::memcpy(&v, b, 8); return v;
  }
  if (t.kind == 'I') {
    if (t.bytes == 1) return static_cast<std::int8_t>(b[0]);
    if (t.bytes == 2) { std::int16_t v; std::memcpy(&v, b, 2); return v; }
    std::int32_t v; std::memcpy(&v, b, 4); return v;
  }
  if (t.bytes == 1) return b[0];
  if (t.bytes == 2) { std::uint16_t v; std::memcpy(&v, b, 2); return v; }
  std::uint32_t v; std::memcpy(&v, b, 4); return v;
}

// Walks the body element by element up to and including the vertex element.
class BodyReader {
 public:
  BodyReader(const PlyHeader& h, std::string_view body, const std::string& path)
      : h_(h), body_(body), path_(path) {}

  void Run(PlyCloud* out) {
    for (const PlyElement& e : h_.elements) {
      const bool vertex = e.name == "vertex";
      int xyz[3] = {-1, -1, -1};
      if (vertex) FindXyz(e, xyz);
      if (e.properties.empty()) {
        if (vertex) Fail(path_, "element vertex has no properties");
        continue;  // nothing to read however large its count
      }
      CheckFits(e);
      if (vertex) {
        out->vertices_in_file = e.count;
        out->points->reserve(static_cast<std::size_t>(e.count));
      }
      std::vector<double> values(e.properties.size());
      for (std::uint64_t i = 0; i < e.count; ++i) {
        for (std::size_t k = 0; k < e.properties.size(); ++k)
          values[k] = ReadProperty(e, i, e.properties[k]);
        if (!vertex) continue;
        const float x = static_cast<float>(values[xyz[0]]), y = static_cast<float>(values[xyz[1]]),
                    z = static_cast<float>(values[xyz[2]]);
        if (std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) out->points->push_back(pcl::PointXYZ(x, y, z));
        else ++out->dropped_nonfinite;
      }
      if (vertex) return;
    }
    Fail(path_, "header has no element vertex");
  }

 private:
  void FindXyz(const PlyElement& e, int xyz[3]) const {
    const char* const names[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      for (std::size_t k = 0; k < e.properties.size(); ++k)
        if (e.properties[k].name == names[a]) xyz[a] = static_cast<int>(k);
      if (xyz[a] < 0) Fail(path_, std::string("element vertex has no property ") + names[a]);
      if (e.properties[xyz[a]].is_list)
        Fail(path_, std::string("vertex property ") + names[a] + " is a list, not a number");
    }
  }

  // Before looping over `count` instances: each needs at least this many bytes.
  void CheckFits(const PlyElement& e) const {
    std::uint64_t min_bytes = 0;
    for (const PlyProperty& p : e.properties)
      min_bytes += h_.format == PlyFormat::kAscii ? 2 : (p.is_list ? p.count_type.bytes : p.type.bytes);
    const std::uint64_t left = body_.size() - pos_;
    if (e.count > 0 && (e.count > left / min_bytes + 1 || e.count * min_bytes - 1 > left))
      Fail(path_, "element " + e.name + ": " + std::to_string(e.count) + " of at least " +
                      std::to_string(min_bytes) + " bytes cannot fit in the " + std::to_string(left) +
                      " bytes left of the file (truncated)");
  }

  [[noreturn]] void Truncated(const PlyElement& e, std::uint64_t i) const {
    Fail(path_, e.name + " " + std::to_string(i) + " of " + std::to_string(e.count) +
                    ": the body ends inside it (truncated)");
  }

  double Binary(const PlyElement& e, std::uint64_t i, const PlyType& t) {
    if (body_.size() - pos_ < static_cast<std::size_t>(t.bytes)) Truncated(e, i);
    const double v = ReadBinary(t, reinterpret_cast<const unsigned char*>(body_.data()) + pos_,
                                h_.format == PlyFormat::kBinaryBigEndian);
    pos_ += t.bytes;
    return v;
  }

  double Ascii(const PlyElement& e, std::uint64_t i, const PlyProperty& p) {
    auto space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
    while (pos_ < body_.size() && space(body_[pos_])) ++pos_;
    const std::size_t start = pos_;
    while (pos_ < body_.size() && !space(body_[pos_])) ++pos_;
    if (pos_ == start) Truncated(e, i);
    const std::string_view tok = body_.substr(start, pos_ - start);
    double v = 0;
    if (!ParseNumberToken(tok, &v))
      Fail(path_, e.name + " " + std::to_string(i) + ": value " + QuoteToken(tok) + " of property " +
                      p.name + " is not a number");
    return v;
  }

  double ReadProperty(const PlyElement& e, std::uint64_t i, const PlyProperty& p) {
    const bool ascii = h_.format == PlyFormat::kAscii;
    if (!p.is_list) return ascii ? Ascii(e, i, p) : Binary(e, i, p.type);
    const double n = ascii ? Ascii(e, i, p) : Binary(e, i, p.count_type);
    if (!(n >= 0) || n != std::floor(n))
      Fail(path_, e.name + " " + std::to_string(i) + ": list " + p.name + " has count " +
                      std::to_string(n));
    const std::uint64_t items = static_cast<std::uint64_t>(n);
    const std::uint64_t per_item = ascii ? 2 : p.type.bytes;
    if (items > (body_.size() - pos_) / per_item + 1) Truncated(e, i);
    for (std::uint64_t k = 0; k < items; ++k) {
      if (ascii) Ascii(e, i, p);
      else Binary(e, i, p.type);
    }
    return n;
  }

  const PlyHeader& h_;
  std::string_view body_;
  const std::string& path_;
  std::size_t pos_ = 0;
};

}  // namespace

PlyCloud ReadPly(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(path + ": cannot open: not a regular file");
  const std::uint64_t bytes = std::filesystem::file_size(path, ec);
  if (ec) throw std::runtime_error(path + ": cannot read its size: " + ec.message());
  if (bytes == 0) Fail(path, "empty file (0 bytes), not a PLY");
  std::ifstream in(path, std::ios::binary);
  // The file's own size bounds this buffer; the header's counts are checked against it.
  std::string data(static_cast<std::size_t>(bytes), '\0');
  if (!in.read(data.data(), static_cast<std::streamsize>(bytes)))
    throw std::runtime_error(path + ": read failed");
  const PlyHeader h = ParseHeader(std::string_view(data).substr(0, kMaxHeaderBytes), path);
  PlyCloud out;
  out.points.reset(new Cloud);
  BodyReader(h, std::string_view(data).substr(h.body_offset), path).Run(&out);
  out.points->width = static_cast<std::uint32_t>(out.points->size());
  out.points->height = 1;
  out.points->is_dense = true;
  return out;
}

void WritePlyBinary(const std::string& path, const Cloud& cloud) {
  std::ostringstream os;
  os << "ply\nformat binary_little_endian 1.0\ncomment written by roomex\nelement vertex "
     << cloud.size() << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  std::string text = os.str();
  text.reserve(text.size() + 12 * cloud.size());
  for (const pcl::PointXYZ& p : cloud) {
    const float v[3] = {p.x, p.y, p.z};
    text.append(reinterpret_cast<const char*>(v), sizeof(v));
  }
  WriteFileAtomic(path, text);
}

}  // namespace roomex::io

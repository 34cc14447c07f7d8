#include "io/config/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <type_traits>
#include <sstream>
#include <utility>
#include <vector>

namespace roomex::io {
namespace {

namespace fs = std::filesystem;

// " (line N)" for a node that came from the parser, "" otherwise.
std::string LineSuffix(const YAML::Node& node) {
  if (!node.IsDefined()) return "";
  const YAML::Mark mark = node.Mark();
  if (mark.is_null() || mark.line < 0) return "";
  return " (line " + std::to_string(mark.line + 1) + ")";
}

std::string KindOf(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "nothing (null)";
    case YAML::NodeType::Scalar:
      // At most a short excerpt: a file that is not YAML (sensor: /etc/passwd) reads as
      // one long scalar, and its text does not belong in an error message.
      return node.Scalar().size() <= 40 ? "\"" + node.Scalar() + "\""
                                        : "\"" + node.Scalar().substr(0, 32) + "...\" (" +
                                              std::to_string(node.Scalar().size()) +
                                              " characters; not a YAML map?)";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Undefined:
      break;
  }
  return "nothing";
}

// A plain (unquoted) scalar; quoted scalars are strings, never numbers or booleans.
bool IsPlainScalar(const YAML::Node& node) { return node.IsScalar() && node.Tag() != "!"; }

// Reads one value of a config; knows the file and the key path for error messages.
class ValueReader {
 public:
  ValueReader(std::string origin, std::string path)
      : origin_(std::move(origin)), path_(std::move(path)) {}

  [[noreturn]] void Fail(const std::string& what, const YAML::Node& node) const {
    throw ConfigError(origin_ + ": " + path_ + ": " + what + LineSuffix(node));
  }
  [[noreturn]] void Expected(const std::string& what, const YAML::Node& node) const {
    Fail("expected " + what + ", got " + KindOf(node), node);
  }

  double Double(const YAML::Node& node) const {
    if (!IsPlainScalar(node)) Expected("a number", node);
    const std::string& s = node.Scalar();
    if (s.empty() || std::isspace(static_cast<unsigned char>(s.front()))) {
      Expected("a number", node);
    }
    std::string lower = s;
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (lower == ".inf" || lower == "+.inf" || lower == "-.inf" || lower == ".nan") {
      Expected("a finite number", node);
    }
    // Decimal only: digits, sign, point and exponent (no hex, no "inf" / "nan" words).
    for (char c : s) {
      if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '+' || c == '-' || c == '.' ||
            c == 'e' || c == 'E')) {
        Expected("a number", node);
      }
    }
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end != s.c_str() + s.size()) Expected("a number", node);
    if (errno == ERANGE || !std::isfinite(v)) Expected("a finite number", node);
    return v;
  }

  int Int(const YAML::Node& node) const {
    if (!IsPlainScalar(node)) Expected("an integer", node);
    const std::string& s = node.Scalar();
    std::size_t i = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
    if (i == s.size()) Expected("an integer", node);
    for (; i < s.size(); ++i) {
      if (!std::isdigit(static_cast<unsigned char>(s[i]))) Expected("an integer", node);
    }
    errno = 0;
    const long long v = std::strtoll(s.c_str(), nullptr, 10);
    if (errno == ERANGE || v < INT_MIN || v > INT_MAX) Fail("integer out of range", node);
    return static_cast<int>(v);
  }

  bool Bool(const YAML::Node& node) const {
    if (IsPlainScalar(node)) {
      const std::string& s = node.Scalar();
      if (s == "true" || s == "True" || s == "TRUE") return true;
      if (s == "false" || s == "False" || s == "FALSE") return false;
    }
    Expected("true or false", node);
  }

  std::string String(const YAML::Node& node) const {
    if (!node.IsScalar()) Expected("a string", node);
    return node.Scalar();
  }

  std::vector<double> DoubleList(const YAML::Node& node) const {
    if (!node.IsSequence()) Expected("a list of numbers", node);
    std::vector<double> out;
    for (std::size_t i = 0; i < node.size(); ++i) {
      out.push_back(ValueReader(origin_, path_ + "[" + std::to_string(i) + "]").Double(node[i]));
    }
    return out;
  }

  const std::string& origin() const { return origin_; }
  const std::string& path() const { return path_; }

 private:
  std::string origin_;
  std::string path_;
};

// A strict reader of one YAML map: every Read() names a known key; Finish() reports the
// first key of the map that nobody read, with the closest known key as a suggestion.
// A null node (a section with nothing under it) reads as an empty map.
class StrictMapReader {
 public:
  StrictMapReader(const YAML::Node& node, std::string origin, std::string prefix)
      : node_(node), origin_(std::move(origin)), prefix_(std::move(prefix)) {
    if (node_.IsNull()) return;
    if (!node_.IsMap()) {
      ValueReader(origin_, prefix_.empty() ? "(top level)" : prefix_)
          .Expected("a map of keys", node_);
    }
    std::set<std::string> seen;
    for (const auto& kv : node_) {
      if (!kv.first.IsScalar()) {
        ValueReader(origin_, PathOf("?")).Fail("keys must be plain names", kv.first);
      }
      const std::string& key = kv.first.Scalar();
      if (!seen.insert(key).second) {
        ValueReader(origin_, PathOf(key)).Fail("duplicate key", kv.first);
      }
    }
  }

  // The value under `key` (undefined when absent); `key` becomes a known key.
  YAML::Node Take(const std::string& key) {
    known_.push_back(key);
    if (node_.IsNull()) return YAML::Node(YAML::NodeType::Undefined);
    for (const auto& kv : node_) {
      if (kv.first.Scalar() == key) return kv.second;
    }
    return YAML::Node(YAML::NodeType::Undefined);
  }

  void Read(const std::string& key, double* out) {
    if (const YAML::Node v = Take(key); v.IsDefined()) *out = Value(key).Double(v);
  }
  void Read(const std::string& key, int* out) {
    if (const YAML::Node v = Take(key); v.IsDefined()) *out = Value(key).Int(v);
  }
  void Read(const std::string& key, bool* out) {
    if (const YAML::Node v = Take(key); v.IsDefined()) *out = Value(key).Bool(v);
  }
  void Read(const std::string& key, std::string* out) {
    if (const YAML::Node v = Take(key); v.IsDefined()) *out = Value(key).String(v);
  }
  void Read(const std::string& key, std::vector<double>* out) {
    if (const YAML::Node v = Take(key); v.IsDefined()) *out = Value(key).DoubleList(v);
  }

  // Throws for the first key (in file order) that was never read.
  void Finish() const {
    if (node_.IsNull()) return;
    for (const auto& kv : node_) {
      const std::string& key = kv.first.Scalar();
      if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
      std::string what = "unknown key";
      const std::string suggestion = ClosestName(key, known_);
      if (!suggestion.empty()) what += ", did you mean " + suggestion + "?";
      ValueReader(origin_, PathOf(key)).Fail(what, kv.first);
    }
  }

  ValueReader Value(const std::string& key) const { return ValueReader(origin_, PathOf(key)); }
  std::string PathOf(const std::string& key) const {
    return prefix_.empty() ? key : prefix_ + "." + key;
  }
  const std::string& origin() const { return origin_; }

 private:
  YAML::Node node_;
  std::string origin_;
  std::string prefix_;
  std::vector<std::string> known_;
};

// Reads one field of an Options struct by its config key (the C++ field's own name);
// enums by their names in EnumChoices().
struct FieldReader {
  StrictMapReader& r;
  template <typename T>
  void operator()(const char* key, T& field) const {
    if constexpr (std::is_enum_v<T>) {
      const YAML::Node v = r.Take(key);
      if (!v.IsDefined()) return;
      const std::string s = r.Value(key).String(v);
      const auto choices = EnumChoices(field);
      std::string names;
      for (std::size_t i = 0; i < choices.size(); ++i) {
        if (s == choices[i].name) {
          field = choices[i].value;
          return;
        }
        names += (i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ");
        names += choices[i].name;
      }
      r.Value(key).Fail("expected " + names + ", got \"" + s + "\"", v);
    } else {
      r.Read(key, &field);
    }
  }
};

template <typename Options>
void ReadFields(StrictMapReader& r, Options* o) {
  o->VisitFields(FieldReader{r});
}

// Runs `validate`, turning std::invalid_argument into a ConfigError of `origin`. The
// message should name the field as "<section>.<field>"; a bare field name gets the
// section added.
template <typename Fn>
void ValidateAs(const std::string& origin, const std::string& section, Fn validate) {
  try {
    validate();
  } catch (const std::invalid_argument& e) {
    std::string msg = e.what();
    if (!section.empty() && msg.rfind(section + ".", 0) != 0) {
      const std::size_t colon = msg.find(':');
      const bool starts_with_field =
          colon != std::string::npos && colon > 0 &&
          std::all_of(msg.begin(), msg.begin() + static_cast<std::ptrdiff_t>(colon), [](char c) {
            return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.';
          });
      msg = section + (starts_with_field ? "." : ": ") + msg;
    }
    throw ConfigError(origin + ": " + msg);
  }
}

// Reads the section `key` of the top-level map into `options` and validates it.
template <typename Options>
void ReadSection(StrictMapReader& top, const std::string& key, Options* options) {
  const YAML::Node node = top.Take(key);
  if (!node.IsDefined()) return;
  StrictMapReader r(node, top.origin(), top.PathOf(key));
  ReadFields(r, options);
  r.Finish();
  ValidateAs(top.origin(), key, [options] { options->Validate(); });
}

YAML::Node ParseYaml(const std::string& text, const std::string& origin) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    std::string where;
    if (!e.mark.is_null()) {
      where = "line " + std::to_string(e.mark.line + 1) + ", column " +
              std::to_string(e.mark.column + 1) + ": ";
    }
    throw ConfigError(origin + ": " + where + "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ": YAML error: " + e.what());
  }
}

// A config is a regular file of at most this many bytes (a FIFO would block, /dev/zero
// never end).
constexpr std::uintmax_t kMaxConfigBytes = 1 << 20;

std::string ReadFileText(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw ConfigError(path + ": config file not found");
  if (fs::is_directory(st)) throw ConfigError(path + ": is a directory, not a file");
  if (!fs::is_regular_file(st))
    throw ConfigError(path + ": not a regular file (a device, FIFO or socket); a config is a "
                             "YAML file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw ConfigError(path + ": cannot read its size: " + ec.message());
  if (size > kMaxConfigBytes)
    throw ConfigError(path + ": " + std::to_string(size) + " bytes, more than a config's " +
                      std::to_string(kMaxConfigBytes) + "; is this the right file?");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open config file");
  std::string text(static_cast<std::size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (in.bad()) throw ConfigError(path + ": cannot read config file");
  return text;
}

// Reads the keys of a sensor (a sensor file's top level or an inline `sensor:` map).
SensorOptions ParseSensor(const YAML::Node& node, const std::string& origin,
                          const std::string& prefix) {
  SensorOptions sensor;
  StrictMapReader r(node, origin, prefix);
  ReadFields(r, &sensor);
  r.Finish();
  ValidateAs(origin, "sensor", [&sensor] { sensor.Validate(); });
  return sensor;
}

SensorOptions LoadSensorFile(const std::string& path) {
  return ParseSensor(ParseYaml(ReadFileText(path), path), path, "");
}

// The sensors bundled with roomex (configs/sensors/ of the source tree).
fs::path BundledSensorDir() {
#ifdef ROOMEX_SOURCE_DIR
  return fs::path(ROOMEX_SOURCE_DIR) / "configs" / "sensors";
#else
  return {};
#endif
}

// `sensor: NAME` names a file relative to the config's directory, or in its sensors/
// folder, or in the bundled configs/sensors/ (".yaml" appended when NAME has no
// extension), so that a config copied elsewhere still finds the bundled sensors.
std::string ResolveSensorFile(const std::string& name, const std::string& base_dir,
                              const ValueReader& value, const YAML::Node& node) {
  if (name.empty()) value.Fail("empty sensor file name", node);
  const fs::path base = base_dir.empty() ? fs::path(".") : fs::path(base_dir);
  auto with_extension = [&name](const fs::path& dir) {
    fs::path p = dir / name;
    if (!p.has_extension()) p += ".yaml";
    return p;
  };
  std::vector<fs::path> candidates = {base / name, with_extension(base / "sensors")};
  const fs::path bundled = BundledSensorDir();
  if (!bundled.empty() && fs::path(name).is_relative())
    candidates.push_back(with_extension(bundled));
  std::error_code ec;
  for (const fs::path& p : candidates) {
    if (fs::is_regular_file(p, ec)) return p.lexically_normal().string();
  }
  std::string tried;
  for (const fs::path& p : candidates) {
    tried += (tried.empty() ? "" : ", ") + p.lexically_normal().string();
  }
  value.Fail("sensor file \"" + name + "\" not found (tried " + tried + ")", node);
}

}  // namespace

namespace {
// Edit distance (insert, delete, substitute), for "did you mean ...?".
std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + cost});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string ClosestName(const std::string& key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_distance = std::string::npos;
  for (const std::string& k : known) {
    const std::size_t d = EditDistance(key, k);
    if (d < best_distance) {
      best_distance = d;
      best = k;
    }
  }
  const std::size_t limit = std::max<std::size_t>(2, std::max(key.size(), best.size()) / 3);
  return best_distance <= limit ? best : "";
}

PipelineOptions ParsePipelineConfig(const std::string& yaml_text, const std::string& origin,
                                    const std::string& base_dir) {
  const YAML::Node root = ParseYaml(yaml_text, origin);
  PipelineOptions options;
  StrictMapReader top(root, origin, "");

  if (const YAML::Node s = top.Take("sensor"); s.IsDefined()) {
    if (s.IsScalar()) {
      const ValueReader value = top.Value("sensor");
      const std::string file = ResolveSensorFile(value.String(s), base_dir, value, s);
      try {
        options.sensor = LoadSensorFile(file);
      } catch (const ConfigError& e) {
        throw ConfigError(std::string(e.what()) + " [sensor file of " + origin + "]");
      }
    } else if (s.IsMap() || s.IsNull()) {
      options.sensor = ParseSensor(s, origin, "sensor");
    } else {
      top.Value("sensor").Expected("a sensor file name or a map of sensor keys", s);
    }
  }
  options.VisitSections([&top](const char* key, auto& section) {
    if constexpr (!std::is_same_v<std::decay_t<decltype(section)>, SensorOptions>)
      ReadSection(top, key, &section);
  });
  top.Finish();

  ValidateAs(origin, "", [&options] { options.Validate(); });
  return options;
}

PipelineOptions LoadPipelineConfig(const std::string& path) {
  const std::string text = ReadFileText(path);
  const std::string base_dir = fs::path(path).parent_path().string();
  return ParsePipelineConfig(text, path, base_dir.empty() ? "." : base_dir);
}

SensorOptions LoadSensorConfig(const std::string& path) { return LoadSensorFile(path); }

}  // namespace roomex::io

#include "apps/flags.h"

#include "io/config/config.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

namespace roomex::app {
namespace fs = std::filesystem;

#ifndef ROOMEX_SOURCE_DIR
#define ROOMEX_SOURCE_DIR "."
#endif

namespace {

constexpr std::size_t kWidth = 79;       // columns of the usage text
constexpr std::size_t kMaxColumn = 30;   // where the help of an option starts, at most

std::string Num(double x) {
  std::ostringstream os;
  os << x;
  return os.str();
}

// "a", "a or b", "a, b or c".
std::string JoinOr(const std::vector<std::string>& words) {
  std::string out;
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (i > 0) out += i + 1 == words.size() ? " or " : ", ";
    out += words[i];
  }
  return out;
}

// `text` word-wrapped to kWidth; the first line continues a line already `col` wide,
// the others start with `indent` spaces.
std::string Wrap(const std::string& text, std::size_t col, std::size_t indent) {
  std::istringstream words(text);
  std::string word, out;
  bool first = true;
  while (words >> word) {
    if (!first && col + 1 + word.size() > kWidth) {
      out += "\n" + std::string(indent, ' ');
      col = indent;
    } else if (!first) {
      out += ' ';
      ++col;
    }
    out += word;
    col += word.size();
    first = false;
  }
  return out;
}

// Rows "  LEFT   help", the help aligned at one column for all of them.
std::string Rows(const std::vector<std::pair<std::string, std::string>>& rows,
                 std::size_t column) {
  std::string out;
  for (const auto& [left, help] : rows) {
    out += left;
    if (left.size() + 2 <= column) {
      out += std::string(column - left.size(), ' ');
    } else {
      out += "\n" + std::string(column, ' ');
    }
    out += Wrap(help, column, column) + "\n";
  }
  return out;
}

// Whether `message` starts with the flag's name (as our own messages do).
bool NamesFlag(const std::string& message, const std::string& flag) {
  return message.compare(0, flag.size(), flag) == 0 &&
         (message.size() == flag.size() || message[flag.size()] == ' ' ||
          message[flag.size()] == ':');
}

}  // namespace

std::string Resolve(const std::string& path) {
  if (path.empty() || fs::exists(path)) return path;
  const fs::path alt = fs::path(ROOMEX_SOURCE_DIR) / path;
  return fs::exists(alt) ? alt.string() : path;
}

bool ParseInt(const std::string& s, long lo, long hi, long* out) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (errno || end == s.c_str() || *end != '\0' || v < lo || v > hi) return false;
  *out = v;
  return true;
}

bool NumberRange::Contains(double x) const {
  return (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
}

std::string NumberRange::ToString() const {
  return (lo_open ? "(" : "[") + Num(lo) + ", " + Num(hi) + (hi_open ? ")" : "]");
}

bool ParseNumber(const std::string& s, const NumberRange& range, double* out) {
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || !range.Contains(x)) return false;
  *out = x;
  return true;
}

int ReportMisuse(const UsageError& e, std::ostream& err) {
  err << "roomex " << e.command() << ": " << e.what() << "\n\n" << e.usage();
  return 2;
}

const std::vector<std::pair<std::string, ExploreMode>>& ExploreModeChoices() {
  static const std::vector<std::pair<std::string, ExploreMode>> choices = [] {
    std::vector<std::pair<std::string, ExploreMode>> c;
    for (ExploreMode m : {ExploreMode::k2d, ExploreMode::kRooms, ExploreMode::kGlobal3d})
      c.emplace_back(ToString(m), m);
    return c;
  }();
  return choices;
}

const std::vector<std::pair<std::string, io::PoseSource>>& PoseSourceChoices() {
  static const std::vector<std::pair<std::string, io::PoseSource>> choices = [] {
    std::vector<std::pair<std::string, io::PoseSource>> c;
    for (io::PoseSource s : {io::PoseSource::kAuto, io::PoseSource::kViewpoint,
                             io::PoseSource::kKitti, io::PoseSource::kTum, io::PoseSource::k3dtk,
                             io::PoseSource::k3dtkOdometry})
      c.emplace_back(io::ToString(s), s);
    return c;
  }();
  return choices;
}

FlagReader::FlagReader(std::string command, std::string description)
    : command_(std::move(command)), description_(std::move(description)) {}

FlagReader& FlagReader::Add(Flag flag) {
  if (flag.name.size() < 3 || flag.name.compare(0, 2, "--") != 0 || flag.name == "--help" ||
      Find(flag.name))
    throw std::logic_error("FlagReader(" + command_ + "): bad or repeated flag '" + flag.name + "'");
  flags_.push_back(std::move(flag));
  return *this;
}

const FlagReader::Flag* FlagReader::Find(const std::string& name) const {
  for (const Flag& f : flags_)
    if (f.name == name) return &f;
  return nullptr;
}

std::string FlagReader::Closest(const std::string& name) const {
  std::vector<std::string> names;
  for (const Flag& f : flags_) names.push_back(f.name);
  return io::ClosestName(name, names);
}

FlagReader& FlagReader::Positional(const std::string& name, const std::string& help,
                                   std::string* target) {
  args_.push_back({name, help, target});
  return *this;
}

FlagReader& FlagReader::Switch(const std::string& flag, const std::string& help, bool* target,
                               bool value) {
  return Add({flag, "", help, "", false, [target, value](const std::string&) { *target = value; }});
}

FlagReader& FlagReader::String(const std::string& flag, const std::string& placeholder,
                               const std::string& help, std::string* target) {
  return Value(flag, placeholder, help, [target](const std::string& v) { *target = v; });
}

FlagReader& FlagReader::Value(const std::string& flag, const std::string& placeholder,
                              const std::string& help,
                              std::function<void(const std::string&)> parse) {
  if (placeholder.empty())
    throw std::logic_error("FlagReader(" + command_ + "): " + flag + " needs a placeholder");
  return Add({flag, placeholder, help, "", false, std::move(parse)});
}

FlagReader& FlagReader::Int(const std::string& flag, const std::string& placeholder,
                            const std::string& help, long lo, long hi,
                            std::function<void(long)> set) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  Value(flag, placeholder, help, [flag, lo, hi, range, set](const std::string& v) {
    long n = 0;
    if (!ParseInt(v, lo, hi, &n))
      throw std::invalid_argument(flag + " " + v + ": expected a whole number in " + range);
    set(n);
  });
  flags_.back().range = placeholder + " in " + range;
  return *this;
}

FlagReader& FlagReader::Double(const std::string& flag, const std::string& placeholder,
                               const std::string& help, const NumberRange& range,
                               std::function<void(double)> set) {
  Value(flag, placeholder, help, [flag, range, set](const std::string& v) {
    double x = 0.0;
    if (!ParseNumber(v, range, &x))
      throw std::invalid_argument(flag + " " + v + ": expected a number in " + range.ToString());
    set(x);
  });
  flags_.back().range = placeholder + " in " + range.ToString();
  return *this;
}

FlagReader& FlagReader::Choice(const std::string& flag, const std::string& help,
                               const std::vector<std::string>& choices,
                               std::function<void(const std::string&)> set) {
  std::string placeholder;
  for (const std::string& c : choices) placeholder += (placeholder.empty() ? "" : "|") + c;
  return Value(flag, placeholder, help, [flag, choices, set](const std::string& v) {
    if (std::find(choices.begin(), choices.end(), v) == choices.end())
      throw std::invalid_argument(flag + " " + v + ": expected " + JoinOr(choices));
    set(v);
  });
}

FlagReader& FlagReader::Required() {
  if (flags_.empty() || flags_.back().placeholder.empty())
    throw std::logic_error("FlagReader(" + command_ + "): Required() after a flag with a value");
  flags_.back().required = true;
  return *this;
}

bool FlagReader::Parse(int argc, char** argv, int first) const {
  return Parse(argc, argv, first, std::cout);
}

bool FlagReader::Parse(int argc, char** argv, int first, std::ostream& help_out) const {
  std::vector<std::string> args;
  for (int i = std::max(first, 1); i < argc; ++i) args.emplace_back(argv[i]);
  return Parse(args, help_out);
}

bool FlagReader::Parse(const std::vector<std::string>& args, std::ostream& help_out) const {
  std::vector<bool> given(flags_.size(), false);
  std::size_t next_arg = 0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& k = args[i];
    if (k == "--help" || k == "-h") {
      help_out << Usage();
      return false;
    }
    if (k.size() > 1 && k[0] == '-') {
      const Flag* f = Find(k);
      if (!f) {
        const std::string near = Closest(k);
        throw Misuse("unknown option " + k + (near.empty() ? "" : " (did you mean " + near + "?)"));
      }
      std::string v;
      const bool takes_value = !f->placeholder.empty();
      if (takes_value) {
        if (i + 1 >= args.size()) throw Misuse(k + " needs a value");
        v = args[++i];
      }
      try {
        f->apply(v);
      } catch (const UsageError&) {
        throw;
      } catch (const std::invalid_argument& e) {
        const std::string m = e.what();
        throw Misuse(NamesFlag(m, k) ? m : k + ": " + m);
      }
      given[static_cast<std::size_t>(f - flags_.data())] = !takes_value || !v.empty();
    } else if (next_arg < args_.size()) {
      *args_[next_arg++].target = k;
    } else if (args_.empty()) {
      throw Misuse("unexpected argument " + k + ": " + command_ + " takes options only");
    } else {
      throw Misuse("unexpected argument " + k + ": " + args_.back().name + " is " +
                   *args_.back().target + " already");
    }
  }
  for (std::size_t i = 0; i < args_.size(); ++i)
    if (i >= next_arg || args_[i].target->empty())
      throw Misuse("missing " + args_[i].name + ": " + args_[i].help);
  for (std::size_t i = 0; i < flags_.size(); ++i)
    if (flags_[i].required && !given[i])
      throw Misuse(flags_[i].name + " " + flags_[i].placeholder + " is required");
  return true;
}

UsageError FlagReader::Misuse(const std::string& message) const {
  return UsageError(message, command_, Usage());
}

std::string FlagReader::Usage() const {
  std::string out = "usage: roomex " + command_;
  for (const Arg& a : args_) out += " " + a.name;
  for (const Flag& f : flags_)
    if (f.required) out += " " + f.name + " " + f.placeholder;
  out += " [options]\n";
  if (!description_.empty()) out += "\n" + Wrap(description_, 0, 0) + "\n";

  std::vector<std::pair<std::string, std::string>> arg_rows, flag_rows;
  for (const Arg& a : args_) arg_rows.emplace_back("  " + a.name, a.help);
  for (const Flag& f : flags_) {
    // The range and "required" go into the help's closing parenthesis, or a new one.
    std::string help = f.help, notes;
    if (!f.range.empty()) notes = f.range;
    if (f.required) notes += (notes.empty() ? "" : "; ") + std::string("required");
    if (!notes.empty() && !help.empty() && help.back() == ')')
      help.insert(help.size() - 1, "; " + notes);
    else if (!notes.empty())
      help += (help.empty() ? "(" : " (") + notes + ")";
    flag_rows.emplace_back("  " + f.name + (f.placeholder.empty() ? "" : " " + f.placeholder),
                           help);
  }
  flag_rows.emplace_back("  -h, --help", "this text");
  std::size_t column = 0;
  for (const auto* rows : {&arg_rows, &flag_rows})
    for (const auto& r : *rows) column = std::max(column, r.first.size() + 2);
  column = std::min(column, kMaxColumn);
  if (!arg_rows.empty()) out += "\narguments:\n" + Rows(arg_rows, column);
  out += "\noptions:\n" + Rows(flag_rows, column);
  return out;
}

}  // namespace roomex::app

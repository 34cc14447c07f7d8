// The command line of every `roomex` subcommand. A subcommand declares its flags once
// (name, value placeholder, one-line help, and where the value goes) and FlagReader
// parses argv strictly against those declarations and generates the --help text from
// them, so that every subcommand's usage has the same layout:
//
//   usage: roomex process DIR [options]
//
//   One paragraph on what the command does.
//
//   arguments:
//     DIR                      the recorded sequence
//   options:
//     --out DIR                the run folder (default runs/<timestamp>)
//     --max-scans N            process at most N scans, N in [1, 100000]
//     -h, --help               this text
//
// Misuse (an unknown flag, a flag without its value, a bad or out-of-range number, a
// value that is not one of the choices, a missing argument or required flag) is a
// UsageError naming the flag; `roomex` prints it with the command's usage on stderr and
// exits 2. --help prints the usage on stdout (exit 0).
#pragma once

#include <functional>
#include <iosfwd>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "io/formats/sequence.h"  // io::PoseSource
#include "pipeline/explorer.h"    // ExploreMode

namespace roomex::app {

// A path as given, or else relative to the source tree (so the program runs from anywhere).
std::string Resolve(const std::string& path);
// A whole number in [lo, hi], the whole string (strtol, base 10); false otherwise.
bool ParseInt(const std::string& s, long lo, long hi, long* out);

// A closed, half-open or open interval of numbers.
struct NumberRange {
  double lo = 0.0;
  double hi = 0.0;
  bool lo_open = false;  // "(lo, ...": lo itself is outside
  bool hi_open = false;  // "..., hi)": hi itself is outside
  bool Contains(double x) const;  // false for NaN
  std::string ToString() const;   // "[0.1, 86400]", "(0, 1]"
};
// A number in `range`, the whole string (strtod); false otherwise.
bool ParseNumber(const std::string& s, const NumberRange& range, double* out);

// Misuse of one command's command line: the message names the flag; the command's name
// and generated usage travel with it. A std::invalid_argument, as misuse always was.
class UsageError : public std::invalid_argument {
 public:
  UsageError(const std::string& message, std::string command, std::string usage)
      : std::invalid_argument(message), command_(std::move(command)), usage_(std::move(usage)) {}
  const std::string& command() const { return command_; }  // "process", "bench rooms"
  const std::string& usage() const { return usage_; }

 private:
  std::string command_;
  std::string usage_;
};
// Reports `e` as every command does: "roomex CMD: MESSAGE", a blank line and the
// command's usage, on `err`. Returns 2, the exit code of misuse.
int ReportMisuse(const UsageError& e, std::ostream& err);

// The choices of the flags several commands share (in the order the errors list them).
const std::vector<std::pair<std::string, ExploreMode>>& ExploreModeChoices();
const std::vector<std::pair<std::string, io::PoseSource>>& PoseSourceChoices();

class FlagReader {
 public:
  // `command` as typed after `roomex` ("explore", "bench rooms"); `description`: one
  // paragraph for the usage text (wrapped there).
  FlagReader(std::string command, std::string description);

  // --- Declarations, in the order the usage lists them. `flag` is "--name"; the targets
  // must outlive Parse(). A value is assigned when its flag is parsed (the last of a
  // repeated flag wins), so a callback sees the flags in command-line order.

  // A positional argument NAME (required), in declaration order.
  FlagReader& Positional(const std::string& name, const std::string& help, std::string* target);
  // A switch without a value: sets *target = value.
  FlagReader& Switch(const std::string& flag, const std::string& help, bool* target,
                     bool value = true);
  // A value taken as it is.
  FlagReader& String(const std::string& flag, const std::string& placeholder,
                     const std::string& help, std::string* target);
  // A value given to `parse`, which may throw std::invalid_argument (its message is
  // prefixed with the flag unless it names it already).
  FlagReader& Value(const std::string& flag, const std::string& placeholder,
                    const std::string& help, std::function<void(const std::string&)> parse);
  // A whole number in [lo, hi]; the help gets "N in [lo, hi]".
  FlagReader& Int(const std::string& flag, const std::string& placeholder,
                  const std::string& help, long lo, long hi, std::function<void(long)> set);
  template <typename T>  // int, unsigned, uint16_t, ..., or std::optional of one
  FlagReader& Int(const std::string& flag, const std::string& placeholder,
                  const std::string& help, long lo, long hi, T* target) {
    return Int(flag, placeholder, help, lo, hi,
               std::function<void(long)>([target](long v) { Assign(target, v); }));
  }
  // A number in `range`; the help gets "S in [lo, hi]".
  FlagReader& Double(const std::string& flag, const std::string& placeholder,
                     const std::string& help, const NumberRange& range,
                     std::function<void(double)> set);
  template <typename T>  // double or std::optional<double>
  FlagReader& Double(const std::string& flag, const std::string& placeholder,
                     const std::string& help, const NumberRange& range, T* target) {
    return Double(flag, placeholder, help, range,
                  std::function<void(double)>([target](double v) { Assign(target, v); }));
  }
  // One of a fixed list of words; the placeholder is "a|b|c".
  FlagReader& Choice(const std::string& flag, const std::string& help,
                     const std::vector<std::string>& choices,
                     std::function<void(const std::string&)> set);
  template <typename E, typename T>  // T: E or std::optional<E>
  FlagReader& Choice(const std::string& flag, const std::string& help,
                     const std::vector<std::pair<std::string, E>>& choices, T* target) {
    std::vector<std::string> words;
    for (const auto& c : choices) words.push_back(c.first);
    return Choice(flag, help, words, [choices, target](const std::string& v) {
      for (const auto& c : choices)
        if (c.first == v) *target = c.second;
    });
  }
  // The flag declared last must be given (with a non-empty value): "FLAG PH is required".
  FlagReader& Required();

  // --- Parsing. args[first..] (args[0] is "roomex"). Returns false when --help or -h was
  // given: the usage went to `help_out` and the command should exit 0. Throws UsageError.
  bool Parse(int argc, char** argv, int first) const;
  bool Parse(int argc, char** argv, int first, std::ostream& help_out) const;
  bool Parse(const std::vector<std::string>& args, std::ostream& help_out) const;  // no argv[0]

  // Misuse found past parsing (flags that exclude each other, ...), as a UsageError.
  UsageError Misuse(const std::string& message) const;
  // Runs the command: a std::invalid_argument `run` throws (misuse only the command can
  // see) becomes this command's UsageError; anything else passes.
  template <typename F>
  auto Run(F&& run) const -> decltype(run()) {
    try {
      return run();
    } catch (const UsageError&) {
      throw;
    } catch (const std::invalid_argument& e) {
      throw Misuse(e.what());
    }
  }

  // The usage text generated from the declarations (ends with a newline).
  std::string Usage() const;
  const std::string& command() const { return command_; }

 private:
  struct Flag {
    std::string name;         // "--out"
    std::string placeholder;  // "DIR"; empty for a switch
    std::string help;
    std::string range;        // "N in [1, 10000]" for a number, appended to the help
    bool required = false;
    std::function<void(const std::string&)> apply;  // the value ("" for a switch)
  };
  struct Arg {
    std::string name;
    std::string help;
    std::string* target;
  };

  template <typename T> struct Plain { using type = T; };
  template <typename T> struct Plain<std::optional<T>> { using type = T; };
  template <typename T, typename V>
  static void Assign(T* target, V v) {
    *target = static_cast<typename Plain<T>::type>(v);
  }

  FlagReader& Add(Flag flag);
  const Flag* Find(const std::string& name) const;
  std::string Closest(const std::string& name) const;  // "" when nothing is close

  std::string command_;
  std::string description_;
  std::vector<Flag> flags_;
  std::vector<Arg> args_;
};

}  // namespace roomex::app

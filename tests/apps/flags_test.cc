#include "apps/flags.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "apps/explore.h"

namespace roomex::app {
namespace {

// One command's declarations, as a subcommand writes them.
struct Demo {
  std::string dir;
  std::string to;
  std::string out = "runs/default";
  bool quiet = false;
  bool figures = true;
  std::optional<int> max_scans;
  unsigned seed = 1;
  double rate_hz = 0.0;
  std::optional<double> tolerance_m;
  std::optional<ExploreMode> mode;
  std::vector<std::string> order;  // what the callbacks saw, in order
  FlagReader flags{"demo", "Does a demonstration of the flag reader, which generates this "
                           "usage text from the declarations below."};

  Demo() {
    flags.Positional("DIR", "the folder", &dir)
        .Value("--to", "HOST:PORT", "the server",
               [this](const std::string& v) {
                 if (v.find(':') == std::string::npos)
                   throw std::invalid_argument("\"" + v + "\": expected HOST:PORT");
                 to = v;
               })
        .Required()
        .String("--out", "DIR", "the run folder (default runs/default)", &out)
        .Int("--max-scans", "N", "stop after N scans", 1, 100000, &max_scans)
        .Int("--seed", "N", "noise seed (default 1)", 0, 4294967295L, &seed)
        .Double("--rate-hz", "R", "scans per second", {0, 10000},
                [this](double r) {
                  rate_hz = r;
                  order.push_back("rate");
                })
        .Double("--tolerance", "M", "metres", {0.0, 1.0, /*lo_open=*/true}, &tolerance_m)
        .Choice("--mode", "the exploration mode", ExploreModeChoices(), &mode)
        .Switch("--no-figures", "no figures", &figures, false)
        .Switch("--quiet", "no progress lines", &quiet);
  }

  // Parses `args` (after `roomex demo`); the UsageError's message when it throws.
  std::string Error(const std::vector<std::string>& args) {
    std::ostringstream help;
    try {
      flags.Parse(args, help);
    } catch (const UsageError& e) {
      EXPECT_EQ(e.command(), "demo");
      EXPECT_EQ(e.usage(), flags.Usage());
      return e.what();
    }
    ADD_FAILURE() << "no UsageError";
    return "";
  }
};

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(FlagsTest, ValuesGoToTheirTargets) {
  Demo d;
  std::ostringstream help;
  ASSERT_TRUE(d.flags.Parse({"d1", "--to", "h:1", "--max-scans", "7", "--seed", "4294967295",
                             "--rate-hz", "2.5", "--tolerance", "1", "--mode", "global3d",
                             "--no-figures", "--quiet", "--out", "o1", "--out", "o2"},
                            help));
  EXPECT_TRUE(help.str().empty());
  EXPECT_EQ(d.dir, "d1");
  EXPECT_EQ(d.to, "h:1");
  EXPECT_EQ(d.max_scans, 7);
  EXPECT_EQ(d.seed, 4294967295u);
  EXPECT_DOUBLE_EQ(d.rate_hz, 2.5);
  EXPECT_EQ(d.tolerance_m, 1.0);
  EXPECT_EQ(d.mode, ExploreMode::kGlobal3d);
  EXPECT_FALSE(d.figures);
  EXPECT_TRUE(d.quiet);
  EXPECT_EQ(d.out, "o2");  // the last one wins
  EXPECT_EQ(d.order, std::vector<std::string>{"rate"});
}

TEST(FlagsTest, DefaultsStayWhenAFlagIsNotGiven) {
  Demo d;
  std::ostringstream help;
  ASSERT_TRUE(d.flags.Parse({"--to", "h:1", "d1"}, help));  // positionals anywhere
  EXPECT_EQ(d.dir, "d1");
  EXPECT_EQ(d.out, "runs/default");
  EXPECT_FALSE(d.max_scans.has_value());
  EXPECT_EQ(d.seed, 1u);
  EXPECT_FALSE(d.mode.has_value());
  EXPECT_TRUE(d.figures);
}

TEST(FlagsTest, UnknownFlagIsRefusedWithTheClosestKnownOne) {
  Demo d;
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--colour", "red"}), "unknown option --colour");
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--max-scan", "3"}),
            "unknown option --max-scan (did you mean --max-scans?)");
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--quite"}),
            "unknown option --quite (did you mean --quiet?)");
  EXPECT_TRUE(Contains(d.Error({"d1", "-q"}), "unknown option -q"));
}

TEST(FlagsTest, MissingValueNamesTheFlag) {
  Demo d;
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--out"}), "--out needs a value");
  EXPECT_EQ(d.Error({"d1", "--to"}), "--to needs a value");
}

TEST(FlagsTest, BadOrOutOfRangeNumbersNameTheFlagAndTheRange) {
  Demo d;
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--max-scans", "0"}),
            "--max-scans 0: expected a whole number in [1, 100000]");
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--max-scans", "100001"}),
            "--max-scans 100001: expected a whole number in [1, 100000]");
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--max-scans", "many"}),
            "--max-scans many: expected a whole number in [1, 100000]");
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--max-scans", "3.5"}),
            "--max-scans 3.5: expected a whole number in [1, 100000]");
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--seed", "-1"}),
            "--seed -1: expected a whole number in [0, 4294967295]");
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--rate-hz", "fast"}),
            "--rate-hz fast: expected a number in [0, 10000]");
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--rate-hz", "10000.5"}),
            "--rate-hz 10000.5: expected a number in [0, 10000]");
  // An open bound: 0 itself is outside (0, 1].
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--tolerance", "0"}),
            "--tolerance 0: expected a number in (0, 1]");
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--tolerance", "nan"}),
            "--tolerance nan: expected a number in (0, 1]");
  EXPECT_FALSE(d.max_scans.has_value());
}

TEST(FlagsTest, ChoiceTakesOnlyItsWords) {
  Demo d;
  EXPECT_EQ(d.Error({"d1", "--to", "h:1", "--mode", "4d"}),
            "--mode 4d: expected 2d, rooms or global3d");
  EXPECT_FALSE(d.mode.has_value());
  std::ostringstream help;
  ASSERT_TRUE(d.flags.Parse({"d1", "--to", "h:1", "--mode", "rooms"}, help));
  EXPECT_EQ(d.mode, ExploreMode::kRooms);

  // Words without an enum, and a callback.
  std::string floor;
  FlagReader f("one", "");
  f.Choice("--floor", "the floor", std::vector<std::string>{"auto"},
           [&](const std::string& v) { floor = v; });
  EXPECT_TRUE(f.Parse({"--floor", "auto"}, help));
  EXPECT_EQ(floor, "auto");
  try {
    f.Parse({"--floor", "sideways"}, help);
    FAIL() << "no UsageError";
  } catch (const UsageError& e) {
    EXPECT_STREQ(e.what(), "--floor sideways: expected auto");
  }
}

TEST(FlagsTest, PositionalsAreCountedAndRequired) {
  Demo d;
  EXPECT_EQ(d.Error({"--to", "h:1"}), "missing DIR: the folder");
  EXPECT_EQ(d.Error({"", "--to", "h:1"}), "missing DIR: the folder");
  EXPECT_EQ(d.Error({"d1", "d2", "--to", "h:1"}), "unexpected argument d2: DIR is d1 already");
  std::ostringstream help;
  FlagReader none("explore", "");
  EXPECT_THROW(none.Parse({"stray"}, help), UsageError);
}

TEST(FlagsTest, RequiredFlagsMustBeGiven) {
  Demo d;
  EXPECT_EQ(d.Error({"d1"}), "--to HOST:PORT is required");
  // An empty value counts as not given.
  std::string out;
  FlagReader f("one", "");
  f.String("--out", "DIR", "the run folder", &out).Required();
  std::ostringstream help;
  EXPECT_TRUE(f.Parse({"--out", "o"}, help));
  EXPECT_EQ(out, "o");
  try {
    f.Parse({"--out", ""}, help);
    FAIL() << "no UsageError";
  } catch (const UsageError& e) {
    EXPECT_STREQ(e.what(), "--out DIR is required");
  }
}

TEST(FlagsTest, ParserErrorsOfAValueAreNamedByTheFlag) {
  Demo d;
  EXPECT_EQ(d.Error({"d1", "--to", "nowhere"}), "--to: \"nowhere\": expected HOST:PORT");
}

TEST(FlagsTest, HelpPrintsTheUsageAndStops) {
  for (const char* h : {"--help", "-h"}) {
    Demo d;
    std::ostringstream help;
    EXPECT_FALSE(d.flags.Parse({"--quiet", h, "--colour"}, help));  // nothing after it parsed
    EXPECT_EQ(help.str(), d.flags.Usage());
    EXPECT_TRUE(d.quiet);
  }
}

TEST(FlagsTest, GeneratedUsageListsEveryFlagAligned) {
  Demo d;
  const std::string usage = d.flags.Usage();
  std::istringstream lines(usage);
  std::string first;
  std::getline(lines, first);
  EXPECT_EQ(first, "usage: roomex demo DIR --to HOST:PORT [options]");
  EXPECT_TRUE(Contains(usage, "\nDoes a demonstration of the flag reader")) << usage;
  EXPECT_TRUE(Contains(usage, "\narguments:\n  DIR ")) << usage;
  EXPECT_TRUE(Contains(usage, "\noptions:\n")) << usage;
  for (const char* flag :
       {"--to HOST:PORT", "--out DIR", "--max-scans N", "--seed N", "--rate-hz R",
        "--tolerance M", "--mode 2d|rooms|global3d", "--no-figures", "--quiet", "-h, --help"})
    EXPECT_TRUE(Contains(usage, "\n  " + std::string(flag) + " ")) << flag << "\n" << usage;
  // Ranges and "required" are generated into the help.
  EXPECT_TRUE(Contains(usage, "stop after N scans (N in [1, 100000])")) << usage;
  EXPECT_TRUE(Contains(usage, "noise seed (default 1; N in [0, 4294967295])")) << usage;
  EXPECT_TRUE(Contains(usage, "metres (M in (0, 1])")) << usage;
  EXPECT_TRUE(Contains(usage, "the server (required)")) << usage;
  // One help column for every row.
  std::set<std::size_t> columns;
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind("  ", 0) != 0 || line.size() < 3 || line[2] == ' ') continue;
    const std::size_t gap = line.find("  ", 2);
    ASSERT_NE(gap, std::string::npos) << line;
    columns.insert(line.find_first_not_of(' ', gap));
    EXPECT_LE(line.size(), 79u) << line;
  }
  EXPECT_EQ(columns.size(), 1u) << usage;
}

TEST(FlagsTest, MisuseAndRunTurnInvalidArgumentsIntoUsageErrors) {
  FlagReader f("demo", "");
  const UsageError e = f.Misuse("--a needs --b");
  EXPECT_STREQ(e.what(), "--a needs --b");
  EXPECT_EQ(e.usage(), f.Usage());
  EXPECT_EQ(f.Run([] { return 4; }), 4);
  EXPECT_THROW(f.Run([]() -> int { throw std::invalid_argument("bad"); }), UsageError);
  EXPECT_THROW(f.Run([]() -> int { throw std::runtime_error("io"); }), std::runtime_error);
  std::ostringstream err;
  EXPECT_EQ(ReportMisuse(e, err), 2);
  EXPECT_EQ(err.str(), "roomex demo: --a needs --b\n\n" + f.Usage());
}

TEST(FlagsTest, NumbersParseWhole) {
  long n = 0;
  EXPECT_TRUE(ParseInt("42", 0, 100, &n));
  EXPECT_EQ(n, 42);
  EXPECT_FALSE(ParseInt("42x", 0, 100, &n));
  EXPECT_FALSE(ParseInt("", 0, 100, &n));
  EXPECT_FALSE(ParseInt("101", 0, 100, &n));
  EXPECT_FALSE(ParseInt("99999999999999999999999", 0, 100, &n));
  double x = 0.0;
  EXPECT_TRUE(ParseNumber("-1000", {-1000, 1000}, &x));
  EXPECT_EQ(x, -1000.0);
  EXPECT_FALSE(ParseNumber("1e4", {-1000, 1000}, &x));
  EXPECT_FALSE(ParseNumber("inf", {-1000, 1000}, &x));
  EXPECT_EQ(Resolve(""), "");
  EXPECT_TRUE(std::filesystem::exists(Resolve("configs/default.yaml")));  // from anywhere
  EXPECT_EQ(Resolve("no/such/file"), "no/such/file");
}

// Every subcommand: --help is its generated usage on stdout (exit 0); misuse is exit 2
// with the message and the same usage on stderr.
struct Cli {
  int rc = 0;
  std::string out, err;
};
Cli RunMain(std::vector<std::string> args) {
  args.insert(args.begin(), "roomex");
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  ::testing::internal::CaptureStderr();
  ::testing::internal::CaptureStdout();
  Cli c;
  c.rc = Main(static_cast<int>(argv.size()), argv.data());
  c.out = ::testing::internal::GetCapturedStdout();
  c.err = ::testing::internal::GetCapturedStderr();
  return c;
}

TEST(FlagsTest, EverySubcommandHasTheSameHelpLayout) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> commands = {
      {{"explore"}, "usage: roomex explore [options]\n"},
      {{"process"}, "usage: roomex process DIR [options]\n"},
      {{"serve"}, "usage: roomex serve --listen HOST:PORT --out DIR [options]\n"},
      {{"feed"}, "usage: roomex feed DIR --to HOST:PORT [options]\n"},
      {{"bench", "rooms"}, "usage: roomex bench rooms DIR --out FILE.json [options]\n"},
  };
  for (const auto& [cmd, first_line] : commands) {
    std::vector<std::string> help = cmd;
    help.push_back("--help");
    const Cli h = RunMain(help);
    EXPECT_EQ(h.rc, 0) << cmd[0];
    EXPECT_EQ(h.out.rfind(first_line, 0), 0u) << h.out;
    EXPECT_TRUE(Contains(h.out, "\noptions:\n")) << h.out;
    EXPECT_TRUE(Contains(h.out, "\n  -h, --help ")) << h.out;
    EXPECT_TRUE(Contains(h.out, "\n  --quiet ")) << h.out;

    std::vector<std::string> bad = cmd;
    bad.push_back("--colour");
    const Cli m = RunMain(bad);
    EXPECT_EQ(m.rc, 2) << cmd[0];
    EXPECT_TRUE(Contains(m.err, "unknown option --colour\n\n" + first_line)) << m.err;
    EXPECT_TRUE(h.out.size() > first_line.size() && Contains(m.err, h.out)) << m.err;
  }
}

}  // namespace
}  // namespace roomex::app

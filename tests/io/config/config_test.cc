#include "io/config/config.h"

#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <type_traits>
#include <vector>

namespace roomex::io {
namespace {

namespace fs = std::filesystem;

// A fresh directory under the test's temporary directory.
fs::path MakeTempDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("roomex_config_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void WriteFile(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

// The message of the ConfigError that parsing `yaml` throws ("" if none).
std::string ParseError(const std::string& yaml) {
  try {
    ParsePipelineConfig(yaml, "test.yaml", ".");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

bool InSensorsDir(const fs::path& p) { return p.parent_path().filename() == "sensors"; }

TEST(ConfigTest, EveryShippedConfigLoads) {
  const fs::path root = fs::path(ROOMEX_SOURCE_DIR) / "configs";
  ASSERT_TRUE(fs::is_directory(root)) << root;
  int found = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file() || entry.path().extension() != ".yaml") continue;
    ++found;
    SCOPED_TRACE(entry.path().string());
    if (InSensorsDir(entry.path())) {
      EXPECT_NO_THROW(LoadSensorConfig(entry.path().string()));
    } else {
      EXPECT_NO_THROW(LoadPipelineConfig(entry.path().string()));
    }
  }
  EXPECT_GE(found, 5);
}

TEST(ConfigTest, ShippedSensorsHaveTheirParameters) {
  const fs::path sensors = fs::path(ROOMEX_SOURCE_DIR) / "configs" / "sensors";
  const SensorOptions vlp = LoadSensorConfig((sensors / "vlp16.yaml").string());
  EXPECT_EQ(vlp.name, "vlp16");
  EXPECT_EQ(vlp.model, SensorOptions::Model::kSpinning);
  ASSERT_EQ(vlp.beam_elevations_deg.size(), 16u);
  EXPECT_DOUBLE_EQ(vlp.beam_elevations_deg.front(), -15.0);
  EXPECT_DOUBLE_EQ(vlp.beam_elevations_deg.back(), 15.0);
  EXPECT_DOUBLE_EQ(vlp.max_range_m, 100.0);

  const SensorOptions sick = LoadSensorConfig((sensors / "sick_lms100_ptu.yaml").string());
  EXPECT_EQ(sick.model, SensorOptions::Model::kPanTilt);
  EXPECT_DOUBLE_EQ(sick.azimuth_min_deg, -135.0);
  EXPECT_DOUBLE_EQ(sick.elevation_max_deg, 45.0);
}

TEST(ConfigTest, DefaultConfigUsesScanner360) {
  const PipelineOptions o =
      LoadPipelineConfig((fs::path(ROOMEX_SOURCE_DIR) / "configs" / "default.yaml").string());
  EXPECT_EQ(o.sensor.name, "scanner360");
  // Everything else keeps the defaults in code.
  const PipelineOptions d;
  EXPECT_EQ(o.vectorize.delta_rho_m, d.vectorize.delta_rho_m);
  EXPECT_EQ(o.explore.mode, d.explore.mode);
}

TEST(ConfigTest, ModeConfigsSetTheMode) {
  const fs::path modes = fs::path(ROOMEX_SOURCE_DIR) / "configs" / "modes";
  EXPECT_EQ(LoadPipelineConfig((modes / "rooms.yaml").string()).explore.mode, ExploreMode::kRooms);
  EXPECT_EQ(LoadPipelineConfig((modes / "2d.yaml").string()).explore.mode, ExploreMode::k2d);
  EXPECT_EQ(LoadPipelineConfig((modes / "global3d.yaml").string()).explore.mode,
            ExploreMode::kGlobal3d);
}

TEST(ConfigTest, EmptyConfigKeepsDefaults) {
  const PipelineOptions o = ParsePipelineConfig("# nothing\n", "empty.yaml", ".");
  const PipelineOptions d;
  EXPECT_EQ(o.sensor.name, d.sensor.name);
  EXPECT_EQ(o.grid.resolution_m, d.grid.resolution_m);
  EXPECT_EQ(o.explore.max_scans, d.explore.max_scans);
}

TEST(ConfigTest, UnknownTopLevelKeyIsAnError) {
  const std::string msg = ParseError("vectorise:\n  delta_rho_m: 0.1\n");
  EXPECT_NE(msg.find("test.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("vectorise: unknown key"), std::string::npos) << msg;
  EXPECT_NE(msg.find("did you mean vectorize?"), std::string::npos) << msg;
}

TEST(ConfigTest, UnknownNestedKeyNamesItsPath) {
  const std::string msg = ParseError("vectorize: {delta_rho: 0.1}\n");
  EXPECT_NE(msg.find("test.yaml: vectorize.delta_rho: unknown key"), std::string::npos) << msg;
  EXPECT_NE(msg.find("did you mean delta_rho_m?"), std::string::npos) << msg;
}

TEST(ConfigTest, UnknownInlineSensorKeyNamesItsPath) {
  const std::string msg = ParseError("sensor:\n  azimuth_step: 1.0\n");
  EXPECT_NE(msg.find("sensor.azimuth_step: unknown key"), std::string::npos) << msg;
  EXPECT_NE(msg.find("azimuth_step_deg"), std::string::npos) << msg;
}

TEST(ConfigTest, DuplicateKeyIsAnError) {
  const std::string msg = ParseError("grid:\n  margin_m: 1\n  margin_m: 2\n");
  EXPECT_NE(msg.find("grid.margin_m"), std::string::npos) << msg;
}

TEST(ConfigTest, OutOfRangeValueNamesTheField) {
  const std::string msg = ParseError("vectorize: {delta_rho_m: -1}\n");
  EXPECT_NE(msg.find("test.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("vectorize.delta_rho_m"), std::string::npos) << msg;
}

TEST(ConfigTest, OutOfRangeSensorValueNamesTheField) {
  const std::string msg = ParseError("sensor: {mount_height_m: -2}\n");
  EXPECT_NE(msg.find("sensor.mount_height_m"), std::string::npos) << msg;
}

TEST(ConfigTest, WrongTypesNameThePath) {
  struct Case {
    std::string yaml;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"vectorize: {delta_rho_m: abc}\n", "vectorize.delta_rho_m: expected a number"},
      {"vectorize: {delta_rho_m: '0.1'}\n", "vectorize.delta_rho_m: expected a number"},
      {"vectorize:\n  delta_rho_m: {a: 1}\n", "vectorize.delta_rho_m: expected a number"},
      {"vectorize: {delta_rho_m: [1, 2]}\n", "vectorize.delta_rho_m: expected a number"},
      {"vectorize: {delta_rho_m: .nan}\n", "vectorize.delta_rho_m: expected a finite number"},
      {"vectorize: {delta_rho_m: }\n", "vectorize.delta_rho_m: expected a number"},
      {"vectorize: {hough_votes: 1.5}\n", "vectorize.hough_votes: expected an integer"},
      {"explore: {max_scans: 1e3}\n", "explore.max_scans: expected an integer"},
      {"explore: {max_scans: 99999999999}\n", "explore.max_scans: integer out of range"},
      {"polygon: {keep_unsegmented_points: 1}\n",
       "polygon.keep_unsegmented_points: expected true or false"},
      {"polygon: {keep_unsegmented_points: yes}\n",
       "polygon.keep_unsegmented_points: expected true or false"},
      {"explore: {mode: 3d}\n", "explore.mode: expected 2d, rooms or global3d"},
      {"explore: {mode: [rooms]}\n", "explore.mode: expected a string"},
      {"sensor: {model: rotating}\n", "sensor.model: expected spinning or pan_tilt"},
      {"sensor: {beam_elevations_deg: 5}\n", "sensor.beam_elevations_deg: expected a list"},
      {"sensor: {beam_elevations_deg: [1, x]}\n",
       "sensor.beam_elevations_deg[1]: expected a number"},
      {"sensor: [1, 2]\n", "sensor: expected a sensor file name or a map"},
      {"grid: 5\n", "grid: expected a map"},
      {"- 1\n- 2\n", "expected a map"},
  };
  for (const Case& c : cases) {
    const std::string msg = ParseError(c.yaml);
    EXPECT_NE(msg.find("test.yaml: "), std::string::npos) << c.yaml << " -> " << msg;
    EXPECT_NE(msg.find(c.expected), std::string::npos) << c.yaml << " -> " << msg;
  }
}

TEST(ConfigTest, ValuesParseIntoTheirFields) {
  const PipelineOptions o = ParsePipelineConfig(
      "polygon:\n"
      "  min_jump_edge_m: 0.8\n"
      "  keep_unsegmented_points: false\n"
      "vectorize: {hough_votes: 20, delta_rho_m: 0.04}\n"
      "slice: {num_directions: 360}\n"
      "grid: {resolution_m: 0.1}\n"
      "plan: {start_snap_m: 0.5}\n"
      "nbv2d: {k1: 2.5}\n"
      "explore: {mode: rooms, max_scans: 7}\n"
      "sensor:\n"
      "  name: inline\n"
      "  model: pan_tilt\n"
      "  beam_elevations_deg: [-1, 0, 1.5]\n",
      "values.yaml", ".");
  EXPECT_EQ(o.polygon.min_jump_edge_m, 0.8);
  EXPECT_FALSE(o.polygon.keep_unsegmented_points);
  EXPECT_EQ(o.vectorize.hough_votes, 20);
  EXPECT_EQ(o.vectorize.delta_rho_m, 0.04);
  EXPECT_EQ(o.slice.num_directions, 360);
  EXPECT_EQ(o.grid.resolution_m, 0.1);
  EXPECT_EQ(o.plan.start_snap_m, 0.5);
  EXPECT_EQ(o.nbv2d.k1, 2.5);
  EXPECT_EQ(o.explore.mode, ExploreMode::kRooms);
  EXPECT_EQ(o.explore.max_scans, 7);
  EXPECT_EQ(o.sensor.name, "inline");
  EXPECT_EQ(o.sensor.model, SensorOptions::Model::kPanTilt);
  EXPECT_EQ(o.sensor.beam_elevations_deg, (std::vector<double>{-1.0, 0.0, 1.5}));
  // Untouched keys keep their defaults.
  EXPECT_EQ(o.polygon.corner_join_m, PolygonOptions().corner_join_m);
}

TEST(ConfigTest, SensorFileNameResolution) {
  const fs::path dir = MakeTempDir("resolution");
  WriteFile(dir / "sensors" / "mine.yaml", "name: mine\nmax_range_m: 12\n");
  WriteFile(dir / "local_sensor.yml", "name: local\n");
  WriteFile(dir / "by_name.yaml", "sensor: mine\n");
  WriteFile(dir / "with_ext.yaml", "sensor: mine.yaml\n");
  WriteFile(dir / "relative.yaml", "sensor: local_sensor.yml\n");
  WriteFile(dir / "sub" / "up.yaml", "sensor: ../sensors/mine.yaml\n");
  WriteFile(dir / "missing.yaml", "sensor: nope\n");

  EXPECT_EQ(LoadPipelineConfig((dir / "by_name.yaml").string()).sensor.name, "mine");
  EXPECT_EQ(LoadPipelineConfig((dir / "by_name.yaml").string()).sensor.max_range_m, 12.0);
  EXPECT_EQ(LoadPipelineConfig((dir / "with_ext.yaml").string()).sensor.name, "mine");
  EXPECT_EQ(LoadPipelineConfig((dir / "relative.yaml").string()).sensor.name, "local");
  EXPECT_EQ(LoadPipelineConfig((dir / "sub" / "up.yaml").string()).sensor.name, "mine");
  // ParsePipelineConfig resolves against its base_dir.
  EXPECT_EQ(ParsePipelineConfig("sensor: mine\n", "text", dir.string()).sensor.name, "mine");

  try {
    LoadPipelineConfig((dir / "missing.yaml").string());
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("missing.yaml: sensor:"), std::string::npos) << msg;
    EXPECT_NE(msg.find("nope"), std::string::npos) << msg;
    EXPECT_NE(msg.find("not found"), std::string::npos) << msg;
  }
}

TEST(ConfigTest, ErrorInSensorFileNamesTheSensorFile) {
  const fs::path dir = MakeTempDir("bad_sensor");
  WriteFile(dir / "sensors" / "bad.yaml", "name: bad\nmax_rnage_m: 12\n");
  WriteFile(dir / "config.yaml", "sensor: bad\n");
  try {
    LoadPipelineConfig((dir / "config.yaml").string());
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.yaml: max_rnage_m: unknown key"), std::string::npos) << msg;
    EXPECT_NE(msg.find("did you mean max_range_m?"), std::string::npos) << msg;
    EXPECT_NE(msg.find("config.yaml"), std::string::npos) << msg;
  }
  EXPECT_THROW(LoadSensorConfig((dir / "sensors" / "bad.yaml").string()), ConfigError);
}

TEST(ConfigTest, SensorFileIsValidated) {
  const fs::path dir = MakeTempDir("invalid_sensor");
  WriteFile(dir / "s.yaml", "min_range_m: 5\nmax_range_m: 2\n");
  try {
    LoadSensorConfig((dir / "s.yaml").string());
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("s.yaml: "), std::string::npos) << msg;
    EXPECT_NE(msg.find("max_range_m"), std::string::npos) << msg;
  }
}

TEST(ConfigTest, YamlSyntaxErrorNamesFileAndLine) {
  const fs::path dir = MakeTempDir("syntax");
  WriteFile(dir / "broken.yaml", "grid:\n  resolution_m: 0.1\n  margin_m: [1, 2\n");
  try {
    LoadPipelineConfig((dir / "broken.yaml").string());
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("broken.yaml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("line "), std::string::npos) << msg;
    EXPECT_NE(msg.find("YAML syntax error"), std::string::npos) << msg;
  }
}

TEST(ConfigTest, MissingFileIsAnError) {
  const std::string path = (MakeTempDir("missing") / "does_not_exist.yaml").string();
  try {
    LoadPipelineConfig(path);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadSensorConfig(path), ConfigError);
}

}  // namespace
}  // namespace roomex::io

namespace roomex::io {
namespace {

// configs/default.yaml says "copy this file and change what you need": a copy elsewhere
// must still find the bundled sensor it names.
TEST(ConfigTest, ACopiedConfigFindsTheBundledSensor) {
  const fs::path dir = MakeTempDir("copied");
  fs::copy_file(fs::path(ROOMEX_SOURCE_DIR) / "configs" / "default.yaml", dir / "mine.yaml");
  const PipelineOptions o = LoadPipelineConfig((dir / "mine.yaml").string());
  EXPECT_EQ(o.sensor.name, "scanner360");
  // A sensor file beside the config still wins over the bundled one.
  WriteFile(dir / "sensors" / "scanner360.yaml", "name: local360\n");
  EXPECT_EQ(LoadPipelineConfig((dir / "mine.yaml").string()).sensor.name, "local360");
}

// Records where each visited field lies in its struct.
struct FieldLayout {
  const char* base = nullptr;
  std::vector<std::pair<std::size_t, std::size_t>> spans;  // offset, size
  std::vector<std::size_t> aligns;
  std::vector<std::string> names;
  template <typename T>
  void operator()(const char* key, T& field) {
    spans.emplace_back(reinterpret_cast<const char*>(&field) - base, sizeof(T));
    aligns.push_back(alignof(T));
    names.push_back(key);
  }
};

// The size the struct would have if it held exactly the visited fields: fields laid out
// in offset order with their alignments, the end rounded up to the largest alignment.
template <typename Options>
void ExpectVisitorCoversEveryField(const char* section) {
  Options o;
  FieldLayout layout;
  layout.base = reinterpret_cast<const char*>(&o);
  o.VisitFields(layout);
  std::vector<std::size_t> order(layout.spans.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return layout.spans[a].first < layout.spans[b].first; });
  std::size_t end = 0, max_align = 1;
  for (std::size_t i : order) {
    const std::size_t align = layout.aligns[i];
    max_align = std::max(max_align, align);
    end = (end + align - 1) / align * align;
    EXPECT_EQ(layout.spans[i].first, end)
        << section << "." << layout.names[i] << ": a field before it is not visited";
    end = layout.spans[i].first + layout.spans[i].second;
  }
  end = (end + max_align - 1) / max_align * max_align;
  EXPECT_EQ(end, sizeof(Options)) << section << ": a field at the end is not visited";
  // And every visited field is a key the config reader takes.
  for (const std::string& name : layout.names)
    EXPECT_EQ(ParseError(std::string(section) + ":\n  " + name + ": ~\n").find("unknown key"),
              std::string::npos)
        << section << "." << name;
}

struct SectionSizes {
  std::size_t covered = 0;
  template <typename T>
  void operator()(const char*, T&) {
    covered += sizeof(T);
  }
};

TEST(ConfigTest, EveryFieldOfEveryOptionsStructHasItsReader) {
  PipelineOptions all;
  int sections = 0;
  all.VisitSections([&sections](const char* key, auto& section) {
    ExpectVisitorCoversEveryField<std::decay_t<decltype(section)>>(key);
    ++sections;
  });
  EXPECT_EQ(sections, 16);
  // PipelineOptions itself: every member is a visited section.
  SectionSizes sl;
  all.VisitSections(sl);
  EXPECT_LE(sizeof(PipelineOptions) - sl.covered, 64u)
      << "PipelineOptions holds a member that is not a visited section";
}

// configs/default.yaml promises to list every key in its comments: each section's
// "# <section>:" line, and every field of it in the comment block above.
TEST(ConfigTest, TheDefaultConfigListsEveryKey) {
  std::ifstream in(fs::path(ROOMEX_SOURCE_DIR) / "configs" / "default.yaml");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  PipelineOptions all;
  all.VisitSections([&text](const char* section, auto& options) {
    if (std::string(section) == "sensor") return;  // a file of its own (configs/sensors)
    const std::string header = "\n# " + std::string(section) + ":\n";  // the key's own line
    const std::size_t at = text.find(header);
    ASSERT_NE(at, std::string::npos) << header;
    const std::size_t block = text.rfind("\n\n", at);  // the comment block above it
    const std::string listed = text.substr(block == std::string::npos ? 0 : block, at - block);
    options.VisitFields([&](const char* key, auto&) {
      const std::string k(key);
      bool found = false;
      for (std::size_t p = listed.find(k); p != std::string::npos; p = listed.find(k, p + 1)) {
        const auto word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
        found |= (p == 0 || !word(listed[p - 1])) &&
                 (p + k.size() >= listed.size() || !word(listed[p + k.size()]));
      }
      EXPECT_TRUE(found) << section << "." << key << " is not listed in configs/default.yaml";
    });
  });
}

}  // namespace
}  // namespace roomex::io

namespace roomex::io {
namespace {

long PeakRssKiB() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss;
}

// Bounded by design: values that used to be accepted and then take minutes and
// gigabytes are refused when the config is read, naming the field.
TEST(ConfigBoundsTest, ValuesThatWouldTakeTheMachineDownAreRefusedNamingTheField) {
  const std::pair<std::string, std::string> cases[] = {
      {"grid:\n  margin_m: 1000\n", "grid.margin_m"},
      {"grid:\n  resolution_m: 0.005\n", "grid.resolution_m"},
      {"sensor:\n  azimuth_step_deg: 0.0001\n", "sensor.azimuth_step_deg"},
      {"sensor:\n  azimuth_step_deg: 0.000000001\n", "sensor.azimuth_step_deg"},
      {"sensor:\n  elevation_step_deg: 0.000000001\n", "sensor.azimuth_step_deg"},
      {"vectorize:\n  hough_theta_deg: 0.0001\n", "vectorize.hough_theta_deg"},
      {"nbv2d:\n  search_step_m: 0.000000001\n  search_max_m: 1000000\n", "nbv2d."},
      {"nbv2d:\n  fallback_radius_m: 1000000\n", "nbv2d.fallback_radius_m"},
      {"voxel:\n  max_voxels: 1e12\n", "voxel.max_voxels"},
  };
  for (const auto& [yaml, field] : cases) {
    const std::string error = ParseError(yaml);
    EXPECT_NE(error.find(field), std::string::npos) << yaml << " -> " << error;
  }
  EXPECT_LT(PeakRssKiB(), 1024L * 1024L);
}

TEST(ConfigBoundsTest, TwoMillionBeamElevationsAreRefusedWithoutQuotingThem) {
  std::string yaml = "sensor:\n  beam_elevations_deg: [";
  for (int i = 0; i < 200000; ++i) yaml += (i ? ",0" : "0");
  yaml += "]\n";
  const std::string error = ParseError(yaml);
  EXPECT_NE(error.find("sensor.beam_elevations_deg"), std::string::npos) << error.substr(0, 300);
  EXPECT_LT(error.size(), 400u);
  EXPECT_LT(PeakRssKiB(), 1024L * 1024L);
}

TEST(ConfigBoundsTest, OnlyRegularFilesOfSaneSizeAreRead) {
  EXPECT_THROW(LoadPipelineConfig("/dev/zero"), ConfigError);
  try {
    LoadPipelineConfig("/dev/zero");
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
  const fs::path dir = MakeTempDir("fifo");
  const fs::path fifo = dir / "config.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  try {
    LoadPipelineConfig(fifo.string());  // must not block
    FAIL() << "a FIFO was read as a config";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
  WriteFile(dir / "big.yaml", "# " + std::string(2 << 20, 'x') + "\n");
  try {
    LoadPipelineConfig((dir / "big.yaml").string());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("more than a config's"), std::string::npos) << e.what();
  }
}

TEST(ConfigBoundsTest, ASensorFileThatIsNotYamlIsQuotedOnlyInPart) {
  const fs::path dir = MakeTempDir("not_yaml_sensor");
  std::string passwd;
  for (int i = 0; i < 30; ++i)
    passwd += "user" + std::to_string(i) + ":x:100" + std::to_string(i) + ":100:User:/home/u:/bin/sh\n";
  WriteFile(dir / "passwd", passwd);
  WriteFile(dir / "c.yaml", "sensor: " + (dir / "passwd").string() + "\n");
  try {
    LoadPipelineConfig((dir / "c.yaml").string());
    FAIL();
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find("user29"), std::string::npos) << what;
    EXPECT_LT(what.size(), 400u) << what;
  }
}

}  // namespace
}  // namespace roomex::io

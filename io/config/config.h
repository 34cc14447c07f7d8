// Strict YAML configuration: every key must be known, every value in range. An error
// names the file and the full key path (e.g. "configs/x.yaml: vectorize.delta_rho: unknown key").
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "pipeline/explorer.h"
#include "stages/sensor.h"

namespace roomex::io {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Loads a pipeline config. Keys that are absent keep their defaults in code. A `sensor:`
// key names a file in configs/sensors/ (relative to the config) or holds a sensor map.
PipelineOptions LoadPipelineConfig(const std::string& path);
// Loads a sensor file (configs/sensors/*.yaml).
SensorOptions LoadSensorConfig(const std::string& path);
// Parses YAML text (for tests); `origin` names it in errors, `base_dir` resolves files.
PipelineOptions ParsePipelineConfig(const std::string& yaml_text, const std::string& origin,
                                    const std::string& base_dir);

// The name of `known` closest to `name` (edit distance), or "" when none is close enough
// to be a typo: for "did you mean ...?" in config and command-line errors.
std::string ClosestName(const std::string& name, const std::vector<std::string>& known);

}  // namespace roomex::io

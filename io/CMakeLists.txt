# Files, configs and reports.
roomex_library(roomex_io
  SOURCES config.cc run_folder.cc svg.cc
  PUBLIC_DEPS roomex_pipeline
  PRIVATE_DEPS yaml-cpp nlohmann_json::nlohmann_json)

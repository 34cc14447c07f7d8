# The run folder, report.json, decisions.jsonl and the figures.
roomex_library(roomex_io_report
  SOURCES run_folder.cc svg.cc voxel_figure.cc chart.cc
  PUBLIC_DEPS roomex_io_formats roomex_pipeline
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

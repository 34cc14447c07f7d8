# Strict YAML -> PipelineOptions.
roomex_library(roomex_io_config
  SOURCES config.cc
  PUBLIC_DEPS roomex_pipeline
  PRIVATE_DEPS roomex_io_formats yaml-cpp)
target_compile_definitions(roomex_io_config PRIVATE ROOMEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

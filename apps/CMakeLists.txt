# The command-line program. The exploration loop is a library so the tests can run it.
roomex_library(roomex_app
  SOURCES explore.cc flags.cc bench_rooms.cc session.cc process.cc serve.cc feed.cc world.cc bench_scale.cc
  PUBLIC_DEPS roomex_io_config roomex_io_report roomex_io_net roomex_io_drivers roomex_sim
              roomex_pipeline
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(roomex_app PRIVATE ROOMEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(roomex main.cc)
target_link_libraries(roomex PRIVATE roomex_app)
roomex_target_settings(roomex)

# The online protocol: framing, messages, the scan journal, sockets.
roomex_library(roomex_io_net
  SOURCES frame.cc messages.cc journal.cc socket.cc
  PUBLIC_DEPS roomex_io_formats roomex_pipeline
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

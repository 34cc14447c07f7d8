# The executive and the scan store. Uses stages only.
roomex_library(roomex_pipeline
  SOURCES options.cc explorer_state.cc modes.cc explorer.cc scan_store.cc
  PUBLIC_DEPS roomex_stages)

# The executive and the scan store. Uses stages only.
roomex_library(roomex_pipeline
  SOURCES explorer.cc scan_store.cc
  PUBLIC_DEPS roomex_stages)

# File formats: PCD, PLY, poses, recorded sequences, model exports, atomic commits.
# pcd_header.cc needs only the C++ standard library (the fuzz target builds it alone).
roomex_library(roomex_io_formats
  SOURCES atomic_file.cc pcd_header.cc pcd.cc ply.cc poses.cc sequence.cc
          model_export.cc octomap_export.cc dense_tiles.cc
  PUBLIC_DEPS roomex_pipeline
  PRIVATE_DEPS roomex_octomap)

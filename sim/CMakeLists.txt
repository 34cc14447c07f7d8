# Simulated worlds, scanner (Embree) and robot. Embree, OpenCV and OctoMap are private.
roomex_library(roomex_sim
  SOURCES world.cc world_yaml.cc world_png.cc world_mesh.cc world_octomap.cc scanner.cc robot.cc
          ground_truth.cc room_score.cc coverage_options.cc solid_index.cc surface_samples.cc
          coverage.cc coverage_oracle.cc coverage_figure.cc world_generator.cc odometry.cc
  PUBLIC_DEPS roomex_stages
  PRIVATE_DEPS embree yaml-cpp roomex_octomap opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(roomex_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

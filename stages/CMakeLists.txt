# The algorithms. Never includes io/ or sim/. CGAL and OpenCV are private.
roomex_library(roomex_stages
  SOURCES types.cc sensor.cc slice.cc vectorize.cc polygon.cc grid.cc plan.cc nbv2d.cc rooms.cc
          voxel.cc reach.cc nbv3d.cc dense.cc room_entry.cc grid_rooms.cc register.cc
  PUBLIC_DEPS roomex_pcl
  PRIVATE_DEPS opencv_core opencv_imgproc CGAL::CGAL roomex_octomap fcl roomex_pcl_registration)
target_include_directories(roomex_stages SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

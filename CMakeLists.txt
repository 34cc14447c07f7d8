cmake_minimum_required(VERSION 3.18)
# C is enabled on purpose: Debian's VTK config (pulled in by PCLConfig) requires MPI::MPI_C,
# and FindMPI can only find the C bindings when the C language is enabled.
project(roomex VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(RoomexHelpers)

# ---- dependencies ---------------------------------------------------------------------
# FCL's config calls find_dependency(Eigen3) in module mode, which Debian does not ship:
# find Eigen's own config first so that Eigen3::Eigen exists before FCL asks for it.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# PCLConfig runs find_package(VTK) for pcl_io's optional VTK support; VTK 9.1 on Debian
# was built with MPI and requires MPI::MPI_C. Find it explicitly so a missing MPI is a
# clear error here rather than an obscure one inside VTK's config.
find_package(MPI REQUIRED COMPONENTS C)
find_package(PCL 1.12 REQUIRED COMPONENTS common io filters kdtree search features registration)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
find_package(CGAL 5 REQUIRED)
find_package(octomap REQUIRED)
find_package(fcl 0.6 REQUIRED)
find_package(embree 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

# Only the PCL modules we use, without ${PCL_LIBRARIES} (which drags every VTK and
# OpenNI library onto the link line although pcl_io already links what it needs).
add_library(roomex_pcl INTERFACE)
target_include_directories(roomex_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIRS})
target_compile_definitions(roomex_pcl INTERFACE ${PCL_DEFINITIONS})
target_link_libraries(roomex_pcl INTERFACE ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES}
  ${PCL_FILTERS_LIBRARIES} ${PCL_KDTREE_LIBRARIES} ${PCL_SEARCH_LIBRARIES} Eigen3::Eigen)
string(REPLACE "-D" "" _pcl_defs "${PCL_DEFINITIONS}")
set_property(TARGET roomex_pcl PROPERTY INTERFACE_COMPILE_DEFINITIONS "${_pcl_defs}")
# Scan registration (GICP, NDT, point-to-plane ICP) and the normals it needs: linked
# PRIVATE by stages/register.cc alone.
add_library(roomex_pcl_registration INTERFACE)
target_link_libraries(roomex_pcl_registration INTERFACE roomex_pcl ${PCL_REGISTRATION_LIBRARIES}
  ${PCL_FEATURES_LIBRARIES})

add_library(roomex_octomap INTERFACE)
target_include_directories(roomex_octomap SYSTEM INTERFACE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(roomex_octomap INTERFACE ${OCTOMAP_LIBRARIES})

# ---- targets: dependencies point one way ------------------------------------------------
#   stages  <- pipeline <- apps
#   stages  <- io, sim  <- apps
add_subdirectory(stages)
add_subdirectory(pipeline)
add_subdirectory(io)
add_subdirectory(sim)
add_subdirectory(apps)

option(ROOMEX_BUILD_TESTS "Build the tests" ON)
option(ROOMEX_BUILD_BENCH "Build the benchmarks" ON)
if(ROOMEX_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(ROOMEX_BUILD_BENCH)
  add_subdirectory(bench)
endif()

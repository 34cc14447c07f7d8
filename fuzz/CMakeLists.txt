# Fuzz targets, a project of their own: configured by scripts/fuzz.sh with clang and
# -fsanitize=fuzzer,address,undefined. Each target builds only its parser's source,
# which needs nothing but the C++ standard library (no PCL, no Eigen).
cmake_minimum_required(VERSION 3.18)
project(roomex_fuzz LANGUAGES CXX)

get_filename_component(ROOMEX_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
set(ROOMEX_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g -O1)

function(roomex_fuzzer name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${ROOMEX_ROOT})
  target_compile_features(${name} PRIVATE cxx_std_17)
  target_compile_options(${name} PRIVATE ${ROOMEX_FUZZ_FLAGS} -Wall -Wextra)
  target_link_options(${name} PRIVATE ${ROOMEX_FUZZ_FLAGS})
endfunction()

roomex_fuzzer(frame_fuzzer ${ROOMEX_ROOT}/fuzz/frame_fuzzer.cc ${ROOMEX_ROOT}/io/net/frame.cc)

# The PCD header parser's target, when its files are there.
if(EXISTS ${ROOMEX_ROOT}/io/formats/pcd_header.cc AND EXISTS ${ROOMEX_ROOT}/fuzz/pcd_header_fuzzer.cc)
  roomex_fuzzer(pcd_header_fuzzer ${ROOMEX_ROOT}/fuzz/pcd_header_fuzzer.cc
                ${ROOMEX_ROOT}/io/formats/pcd_header.cc)
endif()

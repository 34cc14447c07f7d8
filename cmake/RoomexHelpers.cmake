# One place for the project's compile settings: C++17, warnings, sanitizers.
# No directory-wide flags; every target gets its settings through these helpers.

option(ROOMEX_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

function(roomex_target_settings target)
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(ROOMEX_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer)
    # Eigen stops trusting malloc's alignment under ASan and switches to its own aligned
    # allocator, while Debian's PCL was built without ASan: a cloud allocated inside
    # libpcl_io and freed here would then be freed the wrong way. Keep the library's ABI.
    target_compile_definitions(${target} PRIVATE EIGEN_MALLOC_ALREADY_ALIGNED=1)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# roomex_library(NAME SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
function(roomex_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  roomex_target_settings(${name})
endfunction()

# roomex_test(NAME SOURCES ... DEPS ...): one GoogleTest executable, registered with CTest.
# Its files go to build/test_tmp (gtest's TempDir() reads TEST_TMPDIR), which
# `scripts/setup.sh test` empties before the run and removes when every test passed: an
# exploration test writes its scans, tiles and exports, a gigabyte over the suite.
set(ROOMEX_TEST_TMPDIR "${PROJECT_BINARY_DIR}/test_tmp" CACHE INTERNAL "")
function(roomex_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE ROOMEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  roomex_target_settings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 600 ENVIRONMENT "TEST_TMPDIR=${ROOMEX_TEST_TMPDIR}"
                       FIXTURES_REQUIRED roomex_test_tmp)
endfunction()

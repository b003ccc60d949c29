cmake_minimum_required(VERSION 3.25)
project(cmkf VERSION 0.1.0 DESCRIPTION "Verification and validation suite for adaptive navigation filters"
        LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CMKF_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(CMKF_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ${PROJECT_IS_TOP_LEVEL})
option(CMKF_WARNINGS_AS_ERRORS "Treat compiler warnings as errors (on in CI)" OFF)
option(CMKF_WITH_MPI "Build the MPI campaign driver (OpenMPI)" OFF)
# The RapidCheck suite (ctest label `property`; property_tests/README.md).
option(CMKF_BUILD_PROPERTY_TESTS "Build the RapidCheck property tests" ON)
# libFuzzer harnesses of every parser (clang; ci/fuzz). Off: the same harnesses are built with
# a replay driver and run over their seeds and regressions as ctest fuzz_replay.* tests.
# The sized Kalman table (cmkf/include/cmkf/sized_kalman_filter.hpp): model files of 1-9 states
# and 1-4 measurements run with fixed-size Eigen types, about 2x faster per step. Off, every
# model runs with dynamic types (the same equations; results can differ in the last bits, so
# campaign.json records it in provenance.flags). On by default; the pull-request profile turns
# it off (docs/build.md).
option(CMKF_SIZED_KALMAN "Compile the fixed-size Kalman filter table" ON)
# Precompiled headers for the test executables (cmake/CmkfTargets.cmake, docs/build.md). The
# sanitizer profile turns them off, with the unity build, so that every file is compiled on its
# own includes somewhere.
option(CMKF_TEST_PCH "Precompile the test executables' common headers" ON)
# The 1e7-step runs (label `long`): built and run by the nightly profile.
option(CMKF_BUILD_LONG_TESTS "Build the long-run tests (label long)" ON)
option(CMKF_BUILD_FUZZERS "Build the libFuzzer harnesses (needs clang)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# A compiler cache when one is installed (CMKF_USE_CCACHE=OFF, or a launcher of your own, to
# build without it); the build-time figures of docs/build.md are measured without one.
option(CMKF_USE_CCACHE "Compile through ccache when it is installed" ON)
if(CMKF_USE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(CMKF_CCACHE_PROGRAM ccache)
  if(CMKF_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER "${CMKF_CCACHE_PROGRAM}")
  endif()
endif()

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(CmkfTargets)
include(CmkfFuzz)
include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(SPQR REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(tomlplusplus 3 REQUIRED)
find_package(CLI11 2 REQUIRED)
find_path(RANDOM123_INCLUDE_DIR NAMES Random123/philox.h REQUIRED)
add_library(cmkf_random123 INTERFACE)
target_include_directories(cmkf_random123 SYSTEM INTERFACE "${RANDOM123_INCLUDE_DIR}")
add_library(Random123::Random123 ALIAS cmkf_random123)

if(CMKF_BUILD_FUZZERS)
  enable_testing()
endif()
if(CMKF_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(rapidcheck REQUIRED)
  include(GoogleTest)
endif()
if(CMKF_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(cmkf)
add_subdirectory(format)
add_subdirectory(verification)
add_subdirectory(montecarlo)
add_subdirectory(reports)
add_subdirectory(cli)
# Installation and the exported package (every library target).
if(PROJECT_IS_TOP_LEVEL)
  include(CmkfPackaging)
endif()
# The plug-in example builds against the installed package and verifies a user's filter.
if(CMKF_BUILD_TESTS AND PROJECT_IS_TOP_LEVEL)
  set(_ex ${PROJECT_SOURCE_DIR}/examples/user-filter)
  add_test(NAME examples.user_filter
    COMMAND bash ${_ex}/run.sh ${PROJECT_BINARY_DIR} ${_ex} ${PROJECT_BINARY_DIR}/examples-work/user-filter
            ${_ex}/tracking.toml)
  set_tests_properties(examples.user_filter PROPERTIES LABELS "install;example" TIMEOUT 900)
  # The Debian package (ci/package) unpacked into a scratch root: the program, a shipped model,
  # and the consumer and the plug-in example built against it.
  add_test(NAME package.deb
    COMMAND bash ${PROJECT_SOURCE_DIR}/cmake/tests/package_test.sh ${PROJECT_BINARY_DIR}
            ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/package-test ${PROJECT_VERSION})
  set_tests_properties(package.deb PROPERTIES LABELS "install;package" TIMEOUT 900)
endif()
if(CMKF_BUILD_TESTS AND CMKF_BUILD_PROPERTY_TESTS)
  add_subdirectory(property_tests)
endif()

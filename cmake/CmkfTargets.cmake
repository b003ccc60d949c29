# Per-target build settings: warnings are opt-in per target (no directory-scoped flags).
# -Wno-psabi: NormalStream (cmkf/normal_stream.hpp, included through simulator.hpp) has
# multi-versioned code whose local lambdas return GCC vector types; GCC's note that such a
# return would pass differently under AVX concerns interfaces, which these are not.
function(cmkf_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
    -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual -Wno-psabi)
  if(CMKF_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# Floating-point reproducibility: no contraction into FMA, so results are bit-identical
# whatever instruction set the compiler targets (docs/architecture.md, "Exactness").
function(cmkf_target_fp_strict target)
  target_compile_options(${target} PRIVATE -ffp-contract=off)
endfunction()

# The headers every test executable reads (GoogleTest, Eigen, fmt, nlohmann/json and the
# standard library's heaviest), precompiled once into cmkf_test_pch and reused by each
# GoogleTest executable (CMKF_TEST_PCH; docs/build.md). The PCH is built with the tests' own
# flags; a target whose flags differ would read the headers as text, never a wrong PCH.
function(cmkf_test_pch_target)
  if(TARGET cmkf_test_pch)
    return()
  endif()
  set(_src "${PROJECT_BINARY_DIR}/cmkf_test_pch.cpp")
  if(NOT EXISTS "${_src}")
    file(WRITE "${_src}" "// The precompiled headers of the test executables (cmake/CmkfTargets.cmake).\n")
  endif()
  add_library(cmkf_test_pch OBJECT "${_src}")
  target_link_libraries(cmkf_test_pch PRIVATE GTest::gtest GTest::gmock Eigen3::Eigen fmt::fmt
                                              nlohmann_json::nlohmann_json)
  cmkf_target_warnings(cmkf_test_pch)
  cmkf_target_fp_strict(cmkf_test_pch)
  target_precompile_headers(cmkf_test_pch PRIVATE
    <gtest/gtest.h> <gmock/gmock.h> <Eigen/Core> <Eigen/Cholesky> <fmt/format.h>
    <nlohmann/json.hpp> <algorithm> <cmath> <filesystem> <fstream> <functional> <map>
    <memory> <optional> <sstream> <string> <vector>)
endfunction()

# A GoogleTest executable registered with ctest, with labels. NO_PCH: the target compiles with
# flags of its own (the PCH would not match them), so it reads the headers as text.
function(cmkf_add_gtest name)
  cmake_parse_arguments(ARG "NO_PCH" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock)
  cmkf_target_warnings(${name})
  cmkf_target_fp_strict(${name})
  if(CMKF_TEST_PCH AND NOT ARG_NO_PCH)
    cmkf_test_pch_target()
    target_precompile_headers(${name} REUSE_FROM cmkf_test_pch)
  endif()
  # NO_PRETTY_VALUES: a parameter's bytes (pointers among them) would otherwise become part of
  # the test's name, a name that changes from build to build.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES
                       PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

# Shell tests that source the shared checks (cmake/tests/shell_checks.sh: the scratch folder,
# the tally, expect_error, the polling helpers) find them through CMKF_SHELL_CHECKS.
function(cmkf_shell_checks_env)
  foreach(test ${ARGN})
    set_property(TEST ${test} APPEND PROPERTY ENVIRONMENT
                 "CMKF_SHELL_CHECKS=${PROJECT_SOURCE_DIR}/cmake/tests/shell_checks.sh")
  endforeach()
endfunction()

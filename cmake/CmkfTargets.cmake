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

# A GoogleTest executable registered with ctest, with labels.
function(cmkf_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock)
  cmkf_target_warnings(${name})
  cmkf_target_fp_strict(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

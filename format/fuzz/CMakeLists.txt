# The replay driver every module's harnesses link when libFuzzer is not used, and the
# harnesses of this module's readers. Seeds: fuzz/seeds/NAME; inputs the fuzzers found that
# once failed: fuzz/regressions/NAME (both replayed by ctest fuzz_replay.NAME).
if(CMKF_BUILD_TESTS AND NOT CMKF_BUILD_FUZZERS)
  add_library(cmkf_fuzz_replay STATIC replay_main.cpp)
  cmkf_target_warnings(cmkf_fuzz_replay)
endif()
add_library(cmkf_fuzz_harness INTERFACE)
target_include_directories(cmkf_fuzz_harness INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cmkf_fuzz_harness INTERFACE cmkf::format)

cmkf_add_fuzzer(csv_fuzz SOURCES csv_fuzz.cpp LIBS cmkf_fuzz_harness
  SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/seeds/csv ${CMAKE_CURRENT_SOURCE_DIR}/regressions/csv)
cmkf_add_fuzzer(json_fuzz SOURCES json_fuzz.cpp LIBS cmkf_fuzz_harness
  SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/seeds/json ${CMAKE_CURRENT_SOURCE_DIR}/regressions/json)

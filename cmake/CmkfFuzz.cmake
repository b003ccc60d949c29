# Fuzz harnesses (docs/robustness.md, "Fuzzing"). Each harness is one file defining
# LLVMFuzzerTestOneInput over one parser; it is built in one of two forms:
#  - CMKF_BUILD_FUZZERS=ON (clang, ci/fuzz): linked with libFuzzer (-fsanitize=fuzzer), the
#    rest of the build instrumented through CXXFLAGS (-fsanitize=fuzzer-no-link,address,
#    undefined); ctest `fuzz.NAME` runs it for CMKF_FUZZ_SECONDS from its seed folders.
#  - otherwise, with CMKF_BUILD_TESTS: linked with the replay driver (format/fuzz/replay_main.cpp),
#    and ctest `fuzz_replay.NAME` feeds it every seed and every regression input once, so the
#    pull-request profile runs each harness over everything the fuzzers ever found.
# SEEDS: folders of seed inputs (read only); SEED_FILES: single files of the project used as
# seeds as they are (copied into the build folder's fuzz-seeds/NAME). The corpus libFuzzer
# grows goes to the build folder's fuzz-corpus/NAME.
set(CMKF_FUZZ_SECONDS 60 CACHE STRING "Seconds each libFuzzer harness runs under ctest (fuzz.NAME)")
if(CMKF_BUILD_FUZZERS AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "CMKF_BUILD_FUZZERS needs clang (libFuzzer): configure with CXX=clang++")
endif()
if(CMKF_BUILD_FUZZERS AND NOT TARGET cmkf_fuzzers)
  add_custom_target(cmkf_fuzzers)
endif()

function(cmkf_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;SEEDS;SEED_FILES" ${ARGN})
  if(ARG_SEED_FILES)
    set(_seed_copy ${PROJECT_BINARY_DIR}/fuzz-seeds/${name})
    foreach(_file ${ARG_SEED_FILES})
      get_filename_component(_base ${_file} NAME)
      configure_file(${_file} ${_seed_copy}/${_base} COPYONLY)
    endforeach()
    list(APPEND ARG_SEEDS ${_seed_copy})
  endif()
  if(CMKF_BUILD_FUZZERS)
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE ${ARG_LIBS})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(cmkf_fuzzers ${name})
    set(_corpus ${PROJECT_BINARY_DIR}/fuzz-corpus/${name})
    set(_artifacts ${PROJECT_BINARY_DIR}/fuzz-artifacts/${name}/)
    file(MAKE_DIRECTORY ${_corpus} ${_artifacts})
    # -timeout: an input that takes over 10 s is a hang (reported as a failure); -rss_limit_mb:
    # the parsers' memory bound (read_text_file's size cap included) with ASan's overhead.
    add_test(NAME fuzz.${name}
      COMMAND ${name} -max_total_time=${CMKF_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=4096
              -max_len=65536 -print_final_stats=1 -artifact_prefix=${_artifacts}
              ${_corpus} ${ARG_SEEDS})
    set_tests_properties(fuzz.${name} PROPERTIES LABELS "fuzz" TIMEOUT 0)
  elseif(CMKF_BUILD_TESTS)
    add_executable(${name}_replay ${ARG_SOURCES})
    target_link_libraries(${name}_replay PRIVATE ${ARG_LIBS} cmkf_fuzz_replay)
    cmkf_target_warnings(${name}_replay)
    add_test(NAME fuzz_replay.${name} COMMAND ${name}_replay ${ARG_SEEDS})
    set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS "fuzz_replay;unit" TIMEOUT 300)
  endif()
endfunction()

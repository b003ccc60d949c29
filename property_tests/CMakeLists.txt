# Property-based tests (RapidCheck through its GoogleTest integration). Each
# RC_GTEST_PROP is one ctest test, label `property`. RC_PARAMS in the environment sets the
# seed and the case count (README.md: CI and nightly profiles, how to replay a failure); without
# it, default_params.cpp applies the CI profile so that a plain `ctest` is deterministic.
# Generators for every family live in generators.hpp; support.hpp has the assertion helpers.

# The filter library: observability, MA form, covariance matching, least squares, Kalman
# filter, seed model, deterministic numerics and random streams.
cmkf_add_gtest(property_tests
  SOURCES
    observability_properties.cpp
    moment_properties.cpp
    baseline_properties.cpp
    filter_properties.cpp
    seed_properties.cpp
    numerics_properties.cpp
    default_params.cpp
  LIBS cmkf::core rapidcheck rapidcheck_gtest Boost::headers
  LABELS property)
target_include_directories(property_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Two unity batches, not one: its sources are the longest of any test to compile.
set_target_properties(property_tests PROPERTIES UNITY_BUILD_BATCH_SIZE 4)

# The verification layer's streaming moments and chi-square regions, when built.
if(TARGET cmkf::verification)
  cmkf_add_gtest(property_tests_verification
    SOURCES verification_properties.cpp default_params.cpp
    LIBS cmkf::verification cmkf::core rapidcheck rapidcheck_gtest Boost::headers
    LABELS property)
  target_include_directories(property_tests_verification PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()

# Self-checks of the CSV/TOML text generators against reference oracles (toml++ and a small
# CSV reader), for the parser properties of the CLI and campaign modules.
if(TARGET tomlplusplus::tomlplusplus)
  cmkf_add_gtest(property_tests_text
    SOURCES text_generator_properties.cpp default_params.cpp
    LIBS cmkf::core tomlplusplus::tomlplusplus rapidcheck rapidcheck_gtest
    LABELS property)
  target_include_directories(property_tests_text PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()

# The montecarlo module: CSV and recorded-data readers, scenario TOML and --set overlays, the
# `cmkf` binary on valid and invalid inputs (its path is compiled in), and shard merges of small
# campaigns against the whole campaign.
if(TARGET cmkf::montecarlo AND TARGET cmkf_cli)
  cmkf_add_gtest(property_tests_montecarlo
    SOURCES parser_properties.cpp campaign_properties.cpp default_params.cpp
    LIBS cmkf::montecarlo tomlplusplus::tomlplusplus fmt::fmt rapidcheck rapidcheck_gtest
    LABELS property)
  target_include_directories(property_tests_montecarlo PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(property_tests_montecarlo
    PRIVATE CMKF_CLI_PATH="$<TARGET_FILE:cmkf_cli>")
  add_dependencies(property_tests_montecarlo cmkf_cli)
endif()

# cmkf::verification: the statistics of the verification suite (chi-square consistency tests,
# whiteness, exact intervals, multiple testing, convergence-rate fits, streaming moments).
add_library(cmkf_verification
  src/allan.cpp
  src/consistency.cpp
  src/detection.cpp
  src/mismatch.cpp
  src/steady_state.cpp
  src/multiple_testing.cpp
  src/regression.cpp
  src/sample_tests.cpp
  src/single_run.cpp
  src/streaming.cpp
  src/whiteness.cpp)
add_library(cmkf::verification ALIAS cmkf_verification)
target_include_directories(cmkf_verification PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(cmkf_verification PUBLIC cxx_std_20)
# Eigen types appear in the public headers (whiteness.hpp, streaming.hpp), the bootstrap test
# takes the library's counter-based StreamKey (statistics.hpp) and a violated precondition
# throws the library's cmkf::Error (cmkf/error.hpp); Boost.Math and fmt are used only inside
# the sources.
target_link_libraries(cmkf_verification
  PUBLIC Eigen3::Eigen cmkf::core
  PRIVATE Boost::headers fmt::fmt)

if(CMKF_BUILD_TESTS)
  # The tests use Boost.Math directly for reference quantiles and power calculations.
  cmkf_add_gtest(verification_tests
    SOURCES
      tests/allan_test.cpp
      tests/consistency_test.cpp
      tests/intervals_test.cpp
      tests/mismatch_test.cpp
      tests/regression_test.cpp
      tests/single_run_test.cpp
      tests/streaming_test.cpp
      tests/whiteness_test.cpp
    LIBS cmkf::verification Boost::headers
    LABELS unit)
endif()

# cmkf::verify: `cmkf verify` on campaign directories (requirements, predictions, the check
# table, Holm family, evidence.json). Separate from the statistics so that those stay free of
# file formats. It reads campaigns only through cmkf::format (campaign.json carries the model's
# matrices), so it does not depend on the campaign engine; cmkf::core for the predictions
# (lifting, covariance matching's G and Omega, the Whittle information).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/requirements.toml CMKF_REQUIREMENTS_TOML)
configure_file(src/builtin_requirements.cpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/builtin_requirements.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/requirements.toml)
add_library(cmkf_verify
  src/adaptive_null.cpp
  src/campaign_data.cpp
  src/checks.cpp
  src/diagnostics.cpp
  src/evidence.cpp
  src/evidence_check.cpp
  src/junit.cpp
  src/plan.cpp
  src/power.cpp
  src/predictions.cpp
  src/recording_checks.cpp
  src/requirements.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/generated/builtin_requirements.cpp)
add_library(cmkf::verify ALIAS cmkf_verify)
target_link_libraries(cmkf_verify
  PUBLIC cmkf::verification cmkf::format nlohmann_json::nlohmann_json
  PRIVATE cmkf::core Boost::headers fmt::fmt tomlplusplus::tomlplusplus)
if(CMKF_BUILD_TESTS)
  cmkf_add_gtest(verify_tests
    SOURCES tests/asymptotic_regime_test.cpp tests/evidence_test.cpp tests/evidence_model_test.cpp
            tests/evidence_check_test.cpp
            tests/power_test.cpp
            tests/recording_test.cpp
    LIBS cmkf::verify cmkf::core Boost::headers
    LABELS unit)
  # The JUnit writer (`--junit`), against the schema docs/schemas/junit.xsd with xmllint.
  cmkf_add_gtest(junit_tests SOURCES tests/junit_test.cpp LIBS cmkf::verify LABELS unit)
  target_compile_definitions(junit_tests PRIVATE
    CMKF_JUNIT_XSD="${PROJECT_SOURCE_DIR}/docs/schemas/junit.xsd")
endif()

# Both libraries: the public headers of include/, the project's warnings and strict floating
# point (cmake/CmkfTargets.cmake).
foreach(library cmkf_verification cmkf_verify)
  target_include_directories(${library} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  cmkf_target_warnings(${library})
  cmkf_target_fp_strict(${library})
endforeach()

# Fuzz harness of the requirements reader (cmake/CmkfFuzz.cmake).
add_subdirectory(fuzz)

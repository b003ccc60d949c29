cmkf_add_gtest(cmkf_unit_tests
  SOURCES
    det_math_test.cpp
    random_test.cpp
    lti_model_test.cpp
    observability_test.cpp
    least_squares_test.cpp
    moving_average_test.cpp
    covariance_matching_test.cpp
    kalman_filter_test.cpp
    sized_kalman_filter_test.cpp
    seed_model_test.cpp
    simulator_test.cpp
    fisher_test.cpp
    missing_measurements_test.cpp
    partial_measurements_test.cpp
    estimator_registry_test.cpp
  LIBS cmkf::core Boost::headers
  LABELS unit)
target_include_directories(cmkf_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_property(SOURCE sized_kalman_filter_test.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             CMKF_SIZED_KALMAN=$<BOOL:${CMKF_SIZED_KALMAN}>)

# Statistical checks of the predicted spread and consistency (docs/math.md, "Omega and the
# predicted spread"; long simulations, fixed seeds).
cmkf_add_gtest(cmkf_statistical_tests
  SOURCES statistics_test.cpp
  LIBS cmkf::core Boost::headers
  LABELS statistical)
target_include_directories(cmkf_statistical_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The "ml" estimator: sensitivities, fast path against the generic class, robustness,
# and a short Monte Carlo against the Cramer-Rao bound.
cmkf_add_gtest(cmkf_ml_estimator_tests
  SOURCES ml_estimator_test.cpp
  LIBS cmkf::core Boost::headers
  LABELS unit statistical)
target_include_directories(cmkf_ml_estimator_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# Long runs (nightly: label `long`, which the pull-request profile excludes): 1e7 steps per
# estimator keep P symmetric positive definite and every estimate finite.
if(CMKF_BUILD_LONG_TESTS)
  cmkf_add_gtest(cmkf_long_tests
    SOURCES long_run_test.cpp
    LIBS cmkf::core
    LABELS long)
endif()

if(PROJECT_NAME STREQUAL "cmkf")
# Consumer test of the installed package (find_package(cmkf) from a separate project).
add_test(NAME cmkf.find_package_consumer
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${CMAKE_CURRENT_BINARY_DIR}/consumer-work)
set_tests_properties(cmkf.find_package_consumer PROPERTIES LABELS "install" TIMEOUT 300)
endif()
cmkf_add_gtest(cmkf_baseline_tests SOURCES gls_estimator_test.cpp als_estimator_test.cpp sage_husa_estimator_test.cpp vb_estimator_test.cpp LIBS cmkf::core Boost::headers LABELS unit statistical)

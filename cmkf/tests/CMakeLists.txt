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
    seed_model_test.cpp
    simulator_test.cpp
  LIBS cmkf::core Boost::headers
  LABELS unit)
target_include_directories(cmkf_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# Statistical checks of the note's section 3 (long simulations, fixed seeds).
cmkf_add_gtest(cmkf_statistical_tests
  SOURCES statistics_test.cpp
  LIBS cmkf::core Boost::headers
  LABELS statistical)
target_include_directories(cmkf_statistical_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

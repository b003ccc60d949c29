# cmkf: the filter library (model, observability, covariance matching, Kalman filter, seed
# model, truth simulator, counter-based random numbers).
add_library(cmkf_core
  src/error.cpp
  src/det_math.cpp
  src/random.cpp src/normal_stream.cpp
  src/lti_model.cpp
  src/observability.cpp
  src/least_squares.cpp
  src/moving_average.cpp
  src/seed_model.cpp
  src/fisher.cpp
  src/lifting.cpp
  src/detectability.cpp
  src/multirate_filter.cpp
  src/sized_kalman_filter.cpp
  src/simulator.cpp
  src/noise_basis.cpp src/gls_estimator.cpp src/als_estimator.cpp src/vb_estimator.cpp
  src/ml_estimator.cpp src/seed_ml_estimator.cpp src/estimator_instances.cpp
  src/estimator_registry.cpp)
add_library(cmkf::core ALIAS cmkf_core)
# The sized Kalman table (sized_kalman_filter.hpp): fixed-size filters for 1-9 states and 1-4
# measurements, about a third of this library's compile time (docs/build.md).
if(CMKF_SIZED_KALMAN)
  target_sources(cmkf_core PRIVATE src/sized_kalman_small.cpp src/sized_kalman_medium.cpp
                                   src/sized_kalman_large.cpp)
endif()
# The estimator instantiations (estimator_instances.cpp) are the library's longest unit: kept
# out of the unity batches so that they compile beside the rest.
set_source_files_properties(src/estimator_instances.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
set_property(SOURCE src/sized_kalman_filter.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             CMKF_SIZED_KALMAN=$<BOOL:${CMKF_SIZED_KALMAN}>)
target_include_directories(cmkf_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(cmkf_core PUBLIC cxx_std_20)
# Eigen, fmt and Random123 appear in public headers; SuiteSparse only in the sources.
target_link_libraries(cmkf_core
  PUBLIC Eigen3::Eigen fmt::fmt Random123::Random123
  PRIVATE SuiteSparse::SPQR)
set_target_properties(cmkf_core PROPERTIES OUTPUT_NAME cmkf POSITION_INDEPENDENT_CODE ON)
cmkf_target_warnings(cmkf_core)
cmkf_target_fp_strict(cmkf_core)
# The polar method's square roots vectorise (NormalStream, normal_stream.hpp); std::sqrt is
# correctly rounded either way, only errno is not set.
target_compile_options(cmkf_core PRIVATE -fno-math-errno)


# Installation and the exported CMake package: cmake/CmkfPackaging.cmake (all modules).

if(CMKF_BUILD_TESTS)
  add_subdirectory(tests)
endif()

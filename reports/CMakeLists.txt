# Plotting module for the auditor reports: deterministic, self-contained SVG figures.
add_library(cmkf_reports src/svg_plot.cpp)
add_library(cmkf::reports ALIAS cmkf_reports)
target_include_directories(cmkf_reports PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(cmkf_reports PUBLIC cxx_std_20)
target_link_libraries(cmkf_reports PRIVATE fmt::fmt)
cmkf_target_warnings(cmkf_reports)
cmkf_target_fp_strict(cmkf_reports)

if(CMKF_BUILD_TESTS)
  cmkf_add_gtest(reports_tests
    SOURCES tests/svg_plot_test.cpp
    LIBS cmkf::reports fmt::fmt
    LABELS unit)
endif()

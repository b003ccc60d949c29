# cmkf::reports: the auditor reports. A deterministic SVG plotting module, SHA-256 for
# the manifest, and the report generator behind `cmkf report DIR [--pdf]`.
add_library(cmkf_reports
  src/svg_writer.cpp
  src/svg_geometry.cpp
  src/svg_axes.cpp
  src/svg_series.cpp
  src/svg_legend.cpp
  src/svg_figure.cpp
  src/svg_render.cpp
  src/json_doc.cpp
  src/inputs.cpp
  src/figure_helpers.cpp
  src/figures.cpp
  src/figures_seed.cpp
  src/figures_states.cpp
  src/figures_consistency.cpp
  src/figures_whiteness.cpp
  src/figures_parameters.cpp
  src/figures_power.cpp
  src/document.cpp
  src/report_text.cpp
  src/report_facts.cpp
  src/report_summary.cpp
  src/report_configuration.cpp
  src/report_matrix.cpp
  src/report_sections.cpp
  src/report.cpp
  src/recording_report.cpp
  src/recording_inputs.cpp
  src/command.cpp
  src/outputs.cpp
  src/comparison_data.cpp
  src/comparison_tables.cpp
  src/comparison_figures.cpp
  src/comparison_document.cpp
  src/comparison.cpp
  src/allan_command.cpp)
add_library(cmkf::reports ALIAS cmkf_reports)
target_include_directories(cmkf_reports
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE
    ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(cmkf_reports PUBLIC cxx_std_20)
# The report functions throw cmkf::io::InputError and read the campaign format (cmkf::format,
# which also brings the CSV reader, OutputDir and nlohmann_json); the statistics (chi-square regions, window tests) come from
# cmkf::verification; the verdict a report shows is recomputed by cmkf::verify
# (checked_evidence); Boost.Math only for a normal quantile inside the sources. A violated
# precondition (an unusable option or plot style) throws cmkf::Error of cmkf::core.
target_link_libraries(cmkf_reports
  PUBLIC cmkf::format
  PRIVATE cmkf::core cmkf::verification cmkf::verify Boost::headers fmt::fmt)
cmkf_target_warnings(cmkf_reports)
cmkf_target_fp_strict(cmkf_reports)

if(CMKF_BUILD_TESTS)
  cmkf_add_gtest(reports_tests
    SOURCES tests/svg_plot_test.cpp tests/report_test.cpp tests/outputs_test.cpp
            tests/comparison_synthetic_test.cpp tests/synthetic_campaign.cpp
            tests/recording_inputs_test.cpp
    LIBS cmkf::reports cmkf::verification cmkf::verify fmt::fmt nlohmann_json::nlohmann_json
    LABELS unit)
  target_include_directories(reports_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  # The paired estimator comparison on small campaigns run in-process (campaign engine and
  # `cmkf verify`).
  cmkf_add_gtest(reports_comparison_tests
    SOURCES tests/comparison_test.cpp
    LIBS cmkf::reports cmkf::verify cmkf::montecarlo fmt::fmt nlohmann_json::nlohmann_json
    LABELS unit)
endif()

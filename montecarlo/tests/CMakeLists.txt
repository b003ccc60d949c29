cmkf_add_gtest(montecarlo_tests
  SOURCES scenario_test.cpp csv_test.cpp recorded_data_test.cpp reference_data_test.cpp
  LIBS cmkf::montecarlo
  LABELS unit)
target_compile_definitions(montecarlo_tests PRIVATE
  CMKF_REFERENCE_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/seed-scenario-30min")

# End-to-end CLI checks: simulate -> estimate, and every bad input exits 2 with one located line.
add_test(NAME cli.end_to_end_and_bad_input
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:cmkf_cli>
          ${CMAKE_CURRENT_SOURCE_DIR}/data/seed-scenario-30min)
set_tests_properties(cli.end_to_end_and_bad_input PROPERTIES LABELS "cli" TIMEOUT 300)

# cmkf::format: the bottom of the tool's stack: located input errors, strict CSV, atomic output
# directories, and the campaign/evidence file formats that the campaign writer, `cmkf verify`,
# `cmkf report` and `cmkf compare` share (docs/architecture.md).
add_library(cmkf_format
  src/csv.cpp
  src/output_dir.cpp
  src/campaign_format.cpp
  src/json_file.cpp
  src/evidence_format.cpp
  src/estimate_format.cpp
  src/sha256.cpp
  src/file_records.cpp
  src/text_file.cpp
  src/xml_text.cpp)
add_library(cmkf::format ALIAS cmkf_format)
set_target_properties(cmkf_format PROPERTIES EXPORT_NAME format)
target_include_directories(cmkf_format PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(cmkf_format PUBLIC cxx_std_20)
target_link_libraries(cmkf_format PUBLIC Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json)
cmkf_target_warnings(cmkf_format)
cmkf_target_fp_strict(cmkf_format)

# The JSON Schema validator of the published output schemas (docs/schemas/README.md): a
# library of its own, used by the schema tests only.
add_library(cmkf_json_schema STATIC src/json_schema.cpp)
target_include_directories(cmkf_json_schema PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(cmkf_json_schema PUBLIC cxx_std_20)
target_link_libraries(cmkf_json_schema PUBLIC fmt::fmt nlohmann_json::nlohmann_json)
cmkf_target_warnings(cmkf_json_schema)

if(CMKF_BUILD_TESTS)
  cmkf_add_gtest(format_tests
    SOURCES tests/csv_test.cpp tests/campaign_format_test.cpp tests/evidence_format_test.cpp tests/sha256_test.cpp
          tests/file_records_test.cpp tests/output_dir_test.cpp tests/text_file_test.cpp
    LIBS cmkf::format
    LABELS unit)
  # The schema validator, the checker of files against docs/schemas/, and every JSON output
  # of the program validated against its schema (tests/schemas_test.sh).
  cmkf_add_gtest(json_schema_tests
    SOURCES tests/json_schema_test.cpp
    LIBS cmkf_json_schema
    LABELS unit)
  add_executable(cmkf_schema_check tests/schema_check.cpp)
  target_link_libraries(cmkf_schema_check PRIVATE cmkf_json_schema)
  cmkf_target_warnings(cmkf_schema_check)
  add_test(NAME format.output_schemas
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/schemas_test.sh $<TARGET_FILE:cmkf_cli>
            $<TARGET_FILE:cmkf_schema_check> ${PROJECT_SOURCE_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/schemas-work)
  set_tests_properties(format.output_schemas PROPERTIES LABELS "integration" TIMEOUT 300)
endif()

# Fuzz harnesses of the CSV and JSON readers (cmake/CmkfFuzz.cmake, docs/robustness.md).
add_subdirectory(fuzz)

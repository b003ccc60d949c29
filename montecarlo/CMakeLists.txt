# montecarlo: scenario/configuration, file formats, the CLI (`cmkf`) and, later, the campaign
# engine.
add_library(cmkf_montecarlo
  src/scenario.cpp
  src/csv.cpp
  src/output_dir.cpp
  src/recorded_data.cpp
  src/commands.cpp)
add_library(cmkf::montecarlo ALIAS cmkf_montecarlo)
target_include_directories(cmkf_montecarlo PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(cmkf_montecarlo
  PUBLIC cmkf::core nlohmann_json::nlohmann_json
  PRIVATE tomlplusplus::tomlplusplus)
cmkf_target_warnings(cmkf_montecarlo)
cmkf_target_fp_strict(cmkf_montecarlo)

add_executable(cmkf_cli src/main.cpp)
set_target_properties(cmkf_cli PROPERTIES OUTPUT_NAME cmkf RUNTIME_OUTPUT_DIRECTORY
                                          ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(cmkf_cli PRIVATE cmkf::montecarlo CLI11::CLI11 tomlplusplus::tomlplusplus)
cmkf_target_warnings(cmkf_cli)
install(TARGETS cmkf_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(CMKF_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# The `cmkf` program: parses options and calls the modules' commands. It is the only target that
# depends on every module, so every include points down (docs/architecture.md).
configure_file(version.hpp.in "${CMAKE_CURRENT_BINARY_DIR}/generated/cmkf_version.hpp" @ONLY)
add_executable(cmkf_cli main.cpp options.cpp output.cpp process.cpp version.cpp)
set_target_properties(cmkf_cli PROPERTIES OUTPUT_NAME cmkf RUNTIME_OUTPUT_DIRECTORY
                                          ${PROJECT_BINARY_DIR}/bin)
target_include_directories(cmkf_cli PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/generated"
                                            "${PROJECT_BINARY_DIR}/montecarlo/generated")
add_dependencies(cmkf_cli cmkf_git_info)
target_link_libraries(cmkf_cli PRIVATE cmkf::montecarlo cmkf::verify cmkf::reports CLI11::CLI11
                                       tomlplusplus::tomlplusplus fmt::fmt)
if(CMKF_WITH_MPI)
  target_link_libraries(cmkf_cli PRIVATE cmkf::montecarlo_mpi)
  target_compile_definitions(cmkf_cli PRIVATE CMKF_HAVE_MPI=1)
endif()
cmkf_target_warnings(cmkf_cli)
install(TARGETS cmkf_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(CMKF_BUILD_TESTS)
  # Every shipped model through the program, and a model the suite has never seen.
  add_test(NAME models.pipeline
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/model_pipeline_test.sh $<TARGET_FILE:cmkf_cli>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/model-pipeline)
  set_tests_properties(models.pipeline PROPERTIES LABELS "integration" TIMEOUT 900)
  # `--junit`: the JUnit file of a failing campaign, a passing verify and a paired campaign
  # against evidence.json and docs/schemas/junit.xsd; bad paths refused with nothing left.
  add_test(NAME cli.junit
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/junit_test.sh $<TARGET_FILE:cmkf_cli>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/junit)
  set_tests_properties(cli.junit PROPERTIES LABELS "integration" TIMEOUT 600)
  # Integrity: evidence bound to the data it judged and recomputed by every report; every root
  # file tied to its run.json; rewriting a folder's data removes the evidence and report.
  add_test(NAME cli.integrity
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/integrity_test.sh $<TARGET_FILE:cmkf_cli>)
  cmkf_shell_checks_env(cli.integrity)
  set_tests_properties(cli.integrity PROPERTIES LABELS "integration" TIMEOUT 600)
  add_test(NAME cli.version COMMAND $<TARGET_FILE:cmkf_cli> --version)
  set_tests_properties(cli.version PROPERTIES PASS_REGULAR_EXPRESSION "^cmkf [0-9]+\\.[0-9]+\\.[0-9]+ \\(commit [0-9a-f]+")
endif()

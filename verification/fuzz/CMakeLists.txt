# Fuzz harness of the requirements reader (cmake/CmkfFuzz.cmake); the built-in requirements
# file is its seed as it is.
cmkf_add_fuzzer(requirements_fuzz SOURCES requirements_fuzz.cpp LIBS cmkf::verify cmkf_fuzz_harness
  SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/requirements
  SEED_FILES ${CMAKE_CURRENT_SOURCE_DIR}/../requirements.toml)

# Fuzz harnesses of the scenario, model-file, --set, recording (the seed's and a model file's)
# and checkpoint readers
# (cmake/CmkfFuzz.cmake, docs/robustness.md). The shipped model files and the example's model
# are seeds of the scenario harness as they are.
set(_f ${CMAKE_CURRENT_SOURCE_DIR})
cmkf_add_fuzzer(scenario_fuzz SOURCES scenario_fuzz.cpp LIBS cmkf::montecarlo cmkf_fuzz_harness
  SEEDS ${_f}/seeds/scenario ${_f}/regressions/scenario ${PROJECT_SOURCE_DIR}/models
  SEED_FILES ${PROJECT_SOURCE_DIR}/examples/user-filter/tracking.toml)
cmkf_add_fuzzer(set_fuzz SOURCES set_fuzz.cpp LIBS cmkf::montecarlo cmkf_fuzz_harness
  SEEDS ${_f}/seeds/set ${_f}/regressions/set)
cmkf_add_fuzzer(recorded_data_fuzz SOURCES recorded_data_fuzz.cpp
  LIBS cmkf::montecarlo cmkf_fuzz_harness
  SEEDS ${_f}/seeds/recorded_data ${_f}/regressions/recorded_data)
cmkf_add_fuzzer(model_recording_fuzz SOURCES model_recording_fuzz.cpp
  LIBS cmkf::montecarlo cmkf_fuzz_harness
  SEEDS ${_f}/seeds/model_recording ${_f}/regressions/model_recording)
cmkf_add_fuzzer(checkpoint_config_fuzz SOURCES checkpoint_config_fuzz.cpp
  LIBS cmkf::montecarlo cmkf::verification cmkf_fuzz_harness
  SEEDS ${_f}/seeds/checkpoint_config ${_f}/regressions/checkpoint_config)
foreach(_h scenario_fuzz set_fuzz recorded_data_fuzz model_recording_fuzz checkpoint_config_fuzz)
  foreach(_t ${_h} ${_h}_replay)
    if(TARGET ${_t})
      target_include_directories(${_t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src)
      target_compile_definitions(${_t} PRIVATE
        CMKF_FUZZ_MODEL_FILE="${PROJECT_SOURCE_DIR}/models/gnss-10hz.toml")
    endif()
  endforeach()
endforeach()

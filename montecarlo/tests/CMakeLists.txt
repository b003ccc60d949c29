cmkf_add_gtest(montecarlo_tests
  SOURCES scenario_test.cpp recorded_data_test.cpp reference_data_test.cpp
          estimate_uncertainty_test.cpp
  LIBS cmkf::montecarlo
  LABELS unit)
target_include_directories(montecarlo_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src)
target_compile_definitions(montecarlo_tests PRIVATE
  CMKF_REFERENCE_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/seed-scenario-30min")

# Model files (docs/model-files.md): the shipped models, round trips and every bad-file case.
cmkf_add_gtest(model_spec_tests
  SOURCES model_spec_test.cpp model_file_errors_test.cpp model_recording_test.cpp
  LIBS cmkf::montecarlo cmkf::verify
  LABELS unit)
target_include_directories(model_spec_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src)
target_compile_definitions(model_spec_tests PRIVATE
  CMKF_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
  CMKF_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")

# The campaign engine: bit-exact random numbers and truth, the per-axis fast path against the
# 6-state filter, batches of runs against single runs, the accumulators against direct computation, and byte-identity across
# threads, shards and interruptions.
cmkf_add_gtest(campaign_tests
  SOURCES seed_kernel_test.cpp seed_batch_test.cpp histogram_test.cpp campaign_test.cpp
          campaign_config_test.cpp campaign_model_test.cpp model_kernel_test.cpp
  LIBS cmkf::montecarlo cmkf::verification
  LABELS unit
  NO_PCH)  # the seed kernel's flags (-fno-math-errno, as cmkf_montecarlo)
target_include_directories(campaign_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src)
target_compile_options(campaign_tests PRIVATE -fno-math-errno -Wno-psabi)

# End-to-end CLI checks: simulate -> estimate, and every bad input exits 2 with one located line.
add_test(NAME cli.end_to_end_and_bad_input
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:cmkf_cli>
          ${CMAKE_CURRENT_SOURCE_DIR}/data/seed-scenario-30min)
set_tests_properties(cli.end_to_end_and_bad_input PROPERTIES LABELS "cli" TIMEOUT 300)

# `cmkf campaign` / `cmkf merge` from the command line: bad inputs, byte-identity for threads
# and shards, SIGINT and kill -9 followed by --resume, and simulate == campaign run r.
add_test(NAME cli.campaign
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/campaign_cli_test.sh $<TARGET_FILE:cmkf_cli>)
set_tests_properties(cli.campaign PROPERTIES LABELS "cli" TIMEOUT 600)

# `cmkf merge` into a folder: kill -9 then --resume, two merges at once (the lock), SIGINT and
# SIGTERM (exit 130 within a second, no folder left).
add_test(NAME cli.merge
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/merge_cli_test.sh $<TARGET_FILE:cmkf_cli>)
set_tests_properties(cli.merge PROPERTIES LABELS "cli" TIMEOUT 300)

# SIGINT and SIGTERM land within a second inside a campaign's runs (1e12 steps) and in a large
# model's validation; a stop inside runs, then --resume, gives the uninterrupted bytes.
add_test(NAME cli.stops
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stop_cli_test.sh $<TARGET_FILE:cmkf_cli>)
set_tests_properties(cli.stops PROPERTIES LABELS "cli" TIMEOUT 300)
cmkf_shell_checks_env(cli.end_to_end_and_bad_input cli.campaign cli.merge cli.stops)

# `cmkf report` of a 300 000-fix recording: peak memory that does not grow with history.csv.
add_test(NAME cli.report_long_recording
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_long_recording_test.sh $<TARGET_FILE:cmkf_cli>)
set_tests_properties(cli.report_long_recording PROPERTIES LABELS "cli" TIMEOUT 300)

# Robustness corpus (robustness/corpus.tsv): each hostile input exits 2, one located line, no output.
add_test(NAME cli.robustness_corpus
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robustness/robustness_test.sh $<TARGET_FILE:cmkf_cli>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.robustness_corpus PROPERTIES LABELS "cli" TIMEOUT 600)

if(CMKF_WITH_MPI)
  # mpirun -np 2 gives the same bytes as one process.
  find_program(CMKF_MPIEXEC NAMES mpirun mpiexec REQUIRED)
  add_test(NAME cli.campaign_mpi
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/campaign_mpi_test.sh $<TARGET_FILE:cmkf_cli>
            ${CMKF_MPIEXEC})
  set_tests_properties(cli.campaign_mpi PROPERTIES LABELS "cli;mpi" TIMEOUT 600)
endif()

# The seed scenario's 1-hour, 100-run campaign with 2 threads (several minutes: label
# `campaign`, excluded with `ctest -LE campaign`).
add_test(NAME campaign.seed_1h_100_runs
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/campaign_seed_test.sh $<TARGET_FILE:cmkf_cli>)
set_tests_properties(campaign.seed_1h_100_runs PROPERTIES LABELS "campaign" TIMEOUT 3600)
cmkf_shell_checks_env(cli.report_long_recording campaign.seed_1h_100_runs)

# Pull-request profile of the power study: the correct filter passes and each listed fault
# class, at its listed magnitude, is detected (ci/power-study --profile ci).
add_test(NAME verification.power_study_ci
  COMMAND ${CMAKE_COMMAND} -E env CMKF=$<TARGET_FILE:cmkf_cli>
          bash ${PROJECT_SOURCE_DIR}/ci/power-study --profile ci --threads 1
          --out ${CMAKE_CURRENT_BINARY_DIR}/power-ci)
set_tests_properties(verification.power_study_ci PROPERTIES LABELS "power" TIMEOUT 900)

# The model family's ci profile: 3 randomly drawn models, each wrong filter (R x1.2, one
# parameter x2) detected and the correct fixed filter passing (ci/model-family; the nightly
# profile measures the rates on 30).
add_test(NAME verification.model_family_ci
  COMMAND ${CMAKE_COMMAND} -E env CMKF=$<TARGET_FILE:cmkf_cli>
          python3 ${PROJECT_SOURCE_DIR}/ci/model-family --profile ci --runs 100 --threads 1
          --out ${CMAKE_CURRENT_BINARY_DIR}/model-family-ci)
set_tests_properties(verification.model_family_ci PROPERTIES LABELS "power" TIMEOUT 900)

# The report of a real (small) campaign renders in headless Chromium (ci/check-report).
add_test(NAME reports.check_report_chromium
  COMMAND bash -c "rm -rf '${CMAKE_CURRENT_BINARY_DIR}/report-ci' && '$<TARGET_FILE:cmkf_cli>' campaign --runs 20 --seed 3 --set duration=900 --set campaign.raw_runs=3 --quiet --out '${CMAKE_CURRENT_BINARY_DIR}/report-ci'; [ $? -le 1 ] && bash '${PROJECT_SOURCE_DIR}/ci/check-report' '${CMAKE_CURRENT_BINARY_DIR}/report-ci'")
set_tests_properties(reports.check_report_chromium PROPERTIES LABELS "report" TIMEOUT 900)

# The adaptive filter's null and the asymptotic regime on real campaigns of a 3-state model
# (docs/math.md, "The adaptive filter's null").
cmkf_add_gtest(adaptive_null_tests
  SOURCES adaptive_null_test.cpp
  LIBS cmkf::montecarlo cmkf::verify
  LABELS unit)
target_compile_definitions(adaptive_null_tests PRIVATE
  CMKF_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

# `cmkf plan` against real campaigns (the seed scenario and a multi-rate model file).
cmkf_add_gtest(plan_tests
  SOURCES plan_test.cpp
  LIBS cmkf::montecarlo cmkf::verify
  LABELS unit)
target_compile_definitions(plan_tests PRIVATE CMKF_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

# A recording written by an independent program (pure Python: its own random numbers and Kalman
# filter) for a model the project does not ship, with 30% of one component's cells empty and a
# measurement every 2nd step: "ml" within half its sd of the exact batch ML estimate and within
# 4 sd of the truth, `cmkf verify` passing with >= 10 checks, and failing with R x 2.
add_test(NAME montecarlo.independent_recording
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/independent_recording.py $<TARGET_FILE:cmkf_cli>
          ${CMAKE_CURRENT_BINARY_DIR}/independent-recording)
set_tests_properties(montecarlo.independent_recording PROPERTIES LABELS "unit" TIMEOUT 300)

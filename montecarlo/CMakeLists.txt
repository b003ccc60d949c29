# montecarlo: scenario/configuration, file formats, the CLI (`cmkf`) and the campaign engine
# (`cmkf campaign`, `cmkf merge`).
find_package(Threads REQUIRED)

# --- provenance recorded in campaign.json --------------------------------------------------
# Configure time: compiler, flags, build type, dependency versions.
string(TOUPPER "${CMAKE_BUILD_TYPE}" _cmkf_bt)
set(CMKF_RECORDED_FLAGS
    "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_cmkf_bt}} (per target: -ffp-contract=off -fno-math-errno; C++${CMAKE_CXX_STANDARD})")
if(NOT CMKF_SIZED_KALMAN)
  # Model-file results can differ in the last bits without the fixed-size table.
  string(APPEND CMKF_RECORDED_FLAGS " (CMKF_SIZED_KALMAN=OFF)")
endif()
string(STRIP "${CMKF_RECORDED_FLAGS}" CMKF_RECORDED_FLAGS)
set(CMKF_RANDOM123_VERSION "unknown")
find_program(CMKF_DPKG_QUERY dpkg-query)
if(CMKF_DPKG_QUERY)
  execute_process(COMMAND ${CMKF_DPKG_QUERY} -W -f=\${Version} librandom123-dev
                  OUTPUT_VARIABLE _r123 RESULT_VARIABLE _rc ERROR_QUIET)
  if(_rc EQUAL 0 AND NOT _r123 STREQUAL "")
    set(CMKF_RANDOM123_VERSION "${_r123} (Debian package)")
  endif()
endif()
set(CMKF_SUITESPARSE_VERSION "unknown")
if(SPQR_INCLUDE_DIR AND EXISTS "${SPQR_INCLUDE_DIR}/SuiteSparse_config.h")
  file(STRINGS "${SPQR_INCLUDE_DIR}/SuiteSparse_config.h" _ss
       REGEX "^#define SUITESPARSE_(MAIN|SUB|SUBSUB)_VERSION +[0-9]+")
  string(REGEX REPLACE ".*MAIN_VERSION +([0-9]+).*SUB_VERSION +([0-9]+).*SUBSUB_VERSION +([0-9]+).*"
                       "\\1.\\2.\\3" CMKF_SUITESPARSE_VERSION "${_ss}")
endif()
if(CMKF_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  set(CMKF_MPI_VERSION "MPI ${MPI_CXX_VERSION} ${MPI_CXX_LIBRARY_VERSION_STRING}")
  string(STRIP "${CMKF_MPI_VERSION}" CMKF_MPI_VERSION)
else()
  set(CMKF_MPI_VERSION "not built (CMKF_WITH_MPI=OFF)")
endif()
set(_cmkf_gen "${CMAKE_CURRENT_BINARY_DIR}/generated")
configure_file(src/build_config.hpp.in "${_cmkf_gen}/cmkf_build_config.hpp" @ONLY)
# Build time: git commit and dirty flag (rewritten only when they change).
add_custom_target(cmkf_git_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -DOUTPUT=${_cmkf_gen}/cmkf_git_info.hpp -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/git_info.cmake
  BYPRODUCTS "${_cmkf_gen}/cmkf_git_info.hpp"
  COMMENT "Recording the git commit for campaign provenance"
  VERBATIM)

add_library(cmkf_montecarlo
  src/scenario.cpp
  src/model_spec.cpp
  src/model_file.cpp
  src/model_validation.cpp
  src/recorded_data.cpp
  src/model_recording.cpp
  src/model_commands.cpp
  src/pattern_information.cpp
  src/recording_filter.cpp
  src/commands.cpp
  src/estimate_uncertainty.cpp
  src/seed_estimators.cpp
  src/seed_kernel.cpp
  src/seed_recorder.cpp
  src/campaign_plan.cpp
  src/campaign_dir.cpp
  src/model_kernel.cpp
  src/campaign_engine.cpp
  src/campaign.cpp
  src/campaign_fold.cpp
  src/provenance.cpp)
add_library(cmkf::montecarlo ALIAS cmkf_montecarlo)
add_dependencies(cmkf_montecarlo cmkf_git_info)
target_include_directories(cmkf_montecarlo
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE "${_cmkf_gen}")
target_link_libraries(cmkf_montecarlo
  PUBLIC cmkf::core cmkf::format nlohmann_json::nlohmann_json
  PRIVATE tomlplusplus::tomlplusplus cmkf::verification Threads::Threads Boost::headers)
cmkf_target_warnings(cmkf_montecarlo)
cmkf_target_fp_strict(cmkf_montecarlo)
# errno is never read; without it sqrt vectorises in the batched normal generator. The SIMD
# kernel relies on GCC/Clang vector types, whose 32-byte form changes no public ABI here.
target_compile_options(cmkf_montecarlo PRIVATE -fno-math-errno -Wno-psabi)

if(CMKF_WITH_MPI)
  add_library(cmkf_montecarlo_mpi src/mpi_session.cpp)
  add_library(cmkf::montecarlo_mpi ALIAS cmkf_montecarlo_mpi)
  target_link_libraries(cmkf_montecarlo_mpi PUBLIC cmkf::montecarlo PRIVATE MPI::MPI_CXX)
  cmkf_target_warnings(cmkf_montecarlo_mpi)
endif()

# The `cmkf` program itself is the top-level cli/ target (it sits above every module).

if(CMKF_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(CMKF_BUILD_TESTS)
  add_subdirectory(tests)
endif()
# Fuzz harnesses (cmake/CmkfFuzz.cmake; the libFuzzer build is ci/fuzz).
add_subdirectory(fuzz)

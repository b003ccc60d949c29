# Installation and the exported CMake package `cmkf` (find_package(cmkf) gives every library
# target: cmkf::core, cmkf::format, cmkf::verification, cmkf::verify, cmkf::montecarlo,
# cmkf::reports). Included once from the top-level CMakeLists.txt after every module.
include(CMakePackageConfigHelpers)

set(_cmkf_exported
  cmkf_random123:random123
  cmkf_core:core
  cmkf_format:format
  cmkf_verification:verification
  cmkf_verify:verify
  cmkf_montecarlo:montecarlo
  cmkf_reports:reports)
set(_cmkf_targets)
foreach(pair IN LISTS _cmkf_exported)
  string(REPLACE ":" ";" pair "${pair}")
  list(GET pair 0 target)
  list(GET pair 1 name)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  list(APPEND _cmkf_targets ${target})
endforeach()
if(TARGET cmkf_montecarlo_mpi)
  set_target_properties(cmkf_montecarlo_mpi PROPERTIES EXPORT_NAME montecarlo_mpi)
  list(APPEND _cmkf_targets cmkf_montecarlo_mpi)
endif()

install(TARGETS ${_cmkf_targets} EXPORT cmkfTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(dir cmkf format verification montecarlo reports)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/include/cmkf DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/cmkf/models
        OPTIONAL)
# The documentation the program and the package refer to (README.md and docs/), in the Debian
# place for it: share/doc/cmkf.
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(EXPORT cmkfTargets NAMESPACE cmkf:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cmkf)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/cmkfConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cmkfConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cmkf)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmkfConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmkfConfig.cmake
              ${PROJECT_BINARY_DIR}/cmkfConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/FindSPQR.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cmkf)
# The Debian package of all of the above (ci/package).
include(CmkfCPack)

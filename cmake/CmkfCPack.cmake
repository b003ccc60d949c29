# The Debian package cmkf_<version>_<arch>.deb (ci/package; docs/verify-your-filter.md,
# "Installing the Debian package"): everything the install rules of CmkfPackaging.cmake put in
# place, under /usr, so that find_package(cmkf) works after `apt install ./cmkf_*.deb` with no
# CMAKE_PREFIX_PATH. Included from CmkfPackaging.cmake after every install rule.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME cmkf)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_DESCRIPTION
  "The cmkf program (campaign, verify, report, compare, plan) and the C++20 libraries of the
Covariance Matching Kalman Filter suite, with the exported CMake package cmkf
(find_package(cmkf): cmkf::core, cmkf::format, cmkf::verification, cmkf::verify,
cmkf::montecarlo, cmkf::reports), the shipped model files (/usr/share/cmkf/models) and the
documentation (/usr/share/doc/cmkf).")
set(CMKF_PACKAGE_MAINTAINER "cmkf maintainers <maintainers@cmkf.invalid>"
    CACHE STRING "Maintainer field of the Debian package")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${CMKF_PACKAGE_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
# DEB-DEFAULT is <name>_<version>_<arch>.deb while no Debian revision is set; the architecture is
# `dpkg --print-architecture` (CPack asks dpkg).
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
# cpack normally builds the `preinstall` target (that is, `all`) of the tree before installing it.
# The package is made from what is already built instead: ci/package builds cmkf_cli (which
# depends on every installed library) first, and the ctest package test packages its own build
# tree while other tests run from it, where a build must not start. The top-level install script
# installs every rule, exactly as CPACK_INSTALL_CMAKE_PROJECTS would, with the prefix below; it
# strips the program, as Debian ships programs (CPACK_STRIP_FILES does not reach install scripts).
set(CPACK_INSTALL_CMAKE_PROJECTS "")
file(WRITE ${PROJECT_BINARY_DIR}/cmkf_cpack_install.cmake
  "set(CMAKE_INSTALL_DO_STRIP ON)\ninclude(\"${PROJECT_BINARY_DIR}/cmake_install.cmake\")\n")
set(CPACK_INSTALL_SCRIPTS "${PROJECT_BINARY_DIR}/cmkf_cpack_install.cmake")
set(CPACK_INSTALL_PREFIX ${CPACK_PACKAGING_INSTALL_PREFIX})

# Depends: what a consumer of find_package(cmkf) needs. The libraries are static, so their
# dependencies are a consumer's link and configure dependencies: the headers of the public
# interface (Eigen, fmt, nlohmann_json, Random123 in cmkf/include etc.) and every package that
# cmkfConfig.cmake's find_dependency calls look for (with the same minimum versions). Each -dev
# package depends on its runtime library, so the runtime libraries of /usr/bin/cmkf are covered
# even where dpkg-shlibdeps (dpkg-dev) is missing; with it, they are also declared directly.
set(_cmkf_deb_depends
  "libeigen3-dev (>= 3.4)"
  "libfmt-dev"
  "nlohmann-json3-dev (>= 3.11)"
  "libtomlplusplus-dev (>= 3)"
  "libsuitesparse-dev"
  "librandom123-dev"
  "libboost-dev (>= 1.74) | libboost1.74-dev")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "cmake (>= 3.25), g++ (>= 4:12)")
if(CMKF_WITH_MPI)
  # cmkfConfig.cmake finds MPI when the package was built with the MPI driver; mpirun runs it.
  list(APPEND _cmkf_deb_depends "libopenmpi-dev")
  set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "openmpi-bin")
endif()
list(JOIN _cmkf_deb_depends ", " CPACK_DEBIAN_PACKAGE_DEPENDS)
find_program(CMKF_DPKG_SHLIBDEPS dpkg-shlibdeps)
mark_as_advanced(CMKF_DPKG_SHLIBDEPS)
if(CMKF_DPKG_SHLIBDEPS)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
endif()

include(CPack)

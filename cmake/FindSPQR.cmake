# FindSPQR
# --------
# Debian's SuiteSparse 5.12 ships no CMake package configuration, so this module wraps
# SuiteSparseQR (SPQR), CHOLMOD and SuiteSparse_config in imported targets:
#
#   SuiteSparse::SPQR     the QR factorisation used by Eigen's SPQRSupport module
#   SuiteSparse::CHOLMOD  (dependency of SPQR)
#   SuiteSparse::Config   (dependency of both)
#
# Result variables: SPQR_FOUND, SPQR_INCLUDE_DIR, SPQR_LIBRARY.
include(FindPackageHandleStandardArgs)

find_path(SPQR_INCLUDE_DIR NAMES SuiteSparseQR.hpp PATH_SUFFIXES suitesparse)
find_library(SPQR_LIBRARY NAMES spqr)
find_library(SPQR_CHOLMOD_LIBRARY NAMES cholmod)
find_library(SPQR_CONFIG_LIBRARY NAMES suitesparseconfig)

find_package_handle_standard_args(SPQR
  REQUIRED_VARS SPQR_LIBRARY SPQR_CHOLMOD_LIBRARY SPQR_CONFIG_LIBRARY SPQR_INCLUDE_DIR)

if(SPQR_FOUND AND NOT TARGET SuiteSparse::SPQR)
  add_library(SuiteSparse::Config UNKNOWN IMPORTED)
  set_target_properties(SuiteSparse::Config PROPERTIES
    IMPORTED_LOCATION "${SPQR_CONFIG_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${SPQR_INCLUDE_DIR}")
  add_library(SuiteSparse::CHOLMOD UNKNOWN IMPORTED)
  set_target_properties(SuiteSparse::CHOLMOD PROPERTIES
    IMPORTED_LOCATION "${SPQR_CHOLMOD_LIBRARY}"
    INTERFACE_LINK_LIBRARIES SuiteSparse::Config)
  add_library(SuiteSparse::SPQR UNKNOWN IMPORTED)
  set_target_properties(SuiteSparse::SPQR PROPERTIES
    IMPORTED_LOCATION "${SPQR_LIBRARY}"
    INTERFACE_LINK_LIBRARIES SuiteSparse::CHOLMOD)
endif()
mark_as_advanced(SPQR_INCLUDE_DIR SPQR_LIBRARY SPQR_CHOLMOD_LIBRARY SPQR_CONFIG_LIBRARY)

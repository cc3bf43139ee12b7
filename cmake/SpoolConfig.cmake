# SpoolConfig.cmake: find_package(Spool) for a project whose tests run Spool models.
#   cmake -S . -B build -DSpool_DIR=/path/to/spool/cmake [-DSPOOL_EXECUTABLE=/path/to/spool]
# Finds the spool command (SPOOL_EXECUTABLE, else Spool's build/compiler/spool beside this
# directory, else PATH) and provides spool_add_golden_test (SpoolGolden.cmake).
get_filename_component(_spool_root "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)
if(NOT SPOOL_EXECUTABLE AND NOT TARGET spool)
  find_program(SPOOL_EXECUTABLE spool HINTS "${_spool_root}/build/compiler" DOC "the spool command")
endif()
if(NOT SPOOL_EXECUTABLE AND NOT TARGET spool)
  set(Spool_FOUND FALSE)
  set(Spool_NOT_FOUND_MESSAGE "no spool command: build Spool (make) or set SPOOL_EXECUTABLE")
  return()
endif()
include("${CMAKE_CURRENT_LIST_DIR}/SpoolGolden.cmake")
set(Spool_FOUND TRUE)

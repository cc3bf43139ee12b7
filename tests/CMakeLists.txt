# Tests: unit tests of the symbolic core, runtime tests, golden stage dumps,
# diagnostics corpus, simulation checks, models against closed forms and
# published test sets. Everything is registered with ctest; every folder of
# tests/ with a CMakeLists.txt is added (in name order).
file(GLOB spool_test_dirs RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
list(SORT spool_test_dirs)
foreach(f ${spool_test_dirs})
  get_filename_component(dir ${f} DIRECTORY)
  add_subdirectory(${dir})
endforeach()

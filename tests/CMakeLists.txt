# Tests: unit tests of the symbolic core, runtime tests, golden stage dumps,
# diagnostics corpus, simulation checks, models against closed forms and
# published test sets. Everything is registered with ctest; every folder of
# tests/ with a CMakeLists.txt is added (in name order).
# Time limits: SPOOL_T<seconds>, the plain build's limit, 8 times longer under
# the sanitizers (every simulator they build runs several times slower).
if(SPOOL_SANITIZE)
  set(spool_timeout_scale 8)
else()
  set(spool_timeout_scale 1)
endif()
foreach(sec 30 60 120 240 300 600)
  math(EXPR SPOOL_T${sec} "${sec} * ${spool_timeout_scale}")
endforeach()
file(GLOB spool_test_dirs RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
list(SORT spool_test_dirs)
foreach(f ${spool_test_dirs})
  get_filename_component(dir ${f} DIRECTORY)
  add_subdirectory(${dir})
endforeach()

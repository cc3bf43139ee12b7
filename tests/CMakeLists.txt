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
# spool_case_tests(SCRIPT [TIMEOUT SECONDS] [LABELS LABEL...] ARGS ARG...): one test DIR.CASE
# for each function "case_CASE() {" that SCRIPT (in the calling directory DIR) defines, run as
# `sh SCRIPT ARG... CASE`; the directory is configured again when SCRIPT changes.
function(spool_case_tests script)
  cmake_parse_arguments(PARSE_ARGV 1 opt "" "TIMEOUT" "LABELS;ARGS")
  get_filename_component(dir ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  file(STRINGS ${script} lines REGEX "^case_[a-z0-9_]+\\(\\) {")
  foreach(line ${lines})
    string(REGEX REPLACE "^case_([a-z0-9_]+).*" "\\1" c "${line}")
    add_test(NAME ${dir}.${c} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${opt_ARGS} ${c})
    if(opt_TIMEOUT)
      set_tests_properties(${dir}.${c} PROPERTIES TIMEOUT ${opt_TIMEOUT})
    endif()
    if(opt_LABELS)
      set_tests_properties(${dir}.${c} PROPERTIES LABELS "${opt_LABELS}")
    endif()
  endforeach()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${script})
endfunction()
file(GLOB spool_test_dirs RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
list(SORT spool_test_dirs)
foreach(f ${spool_test_dirs})
  get_filename_component(dir ${f} DIRECTORY)
  add_subdirectory(${dir})
endforeach()

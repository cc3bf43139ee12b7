# The real-time step: scheme, partition and stability (tests/rt/rt.sh).
# one test per case_NAME function of rt.sh
file(STRINGS rt.sh rt_cases REGEX "^case_[a-z0-9_]+\\(\\) {$")
foreach(line ${rt_cases})
  string(REGEX REPLACE "^case_([a-z0-9_]+).*" "\\1" c "${line}")
  add_test(NAME rt.${c} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/rt.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR} ${c})
  set_tests_properties(rt.${c} PROPERTIES TIMEOUT ${SPOOL_T120})
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS rt.sh)

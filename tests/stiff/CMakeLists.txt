# Published stiff test problems (the Bari test set) through the whole tool:
# CVODE against the published reference solutions, the real-time partition
# and its verification; one test per case_NAME of stiff.sh.
file(STRINGS stiff.sh stiff_cases REGEX "^case_[a-z0-9_]+\\(\\) {$")
foreach(line ${stiff_cases})
  string(REGEX REPLACE "^case_([a-z0-9_]+).*" "\\1" c "${line}")
  add_test(NAME stiff.${c} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/stiff.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR} ${c})
  set_tests_properties(stiff.${c} PROPERTIES TIMEOUT ${SPOOL_T240})
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS stiff.sh)

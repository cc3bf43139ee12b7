# Index reduction: constraints between states (ideal gears, planetary sets,
# locked clutches), one test per case_NAME function of index.sh.
file(STRINGS index.sh index_cases REGEX "^case_[a-z0-9_]+\\(\\) {$")
foreach(line ${index_cases})
  string(REGEX REPLACE "^case_([a-z0-9_]+).*" "\\1" c "${line}")
  add_test(NAME index.${c} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/index.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR} ${c})
  set_tests_properties(index.${c} PROPERTIES TIMEOUT ${SPOOL_T120})
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS index.sh)

# Events and held relations (tests/events/events.sh): one test per case_NAME function.
file(STRINGS events.sh events_cases REGEX "^case_[a-z0-9_]+\\(\\) {")
foreach(line ${events_cases})
  string(REGEX REPLACE "^case_([a-z0-9_]+).*" "\\1" c "${line}")
  add_test(NAME events.${c} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/events.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR} ${c})
  set_tests_properties(events.${c} PROPERTIES TIMEOUT ${SPOOL_T120})
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS events.sh)

# The powertrain library around the gearbox (models/lib/powertrain.spool)
# against closed forms and the thesis's figures; one test per case_NAME of powertrain.sh.
file(STRINGS powertrain.sh pt_cases REGEX "^case_[a-z0-9_]+\\(\\) {$")
foreach(line ${pt_cases})
  string(REGEX REPLACE "^case_([a-z0-9_]+).*" "\\1" c "${line}")
  add_test(NAME powertrain.${c} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/powertrain.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR} ${c})
  set_tests_properties(powertrain.${c} PROPERTIES TIMEOUT ${SPOOL_T120})
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS powertrain.sh)

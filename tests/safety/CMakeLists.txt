# Safety of spool run (issue 12): nothing lost, nothing silent. One ctest per case_NAME of safety.sh.
file(STRINGS safety.sh safety_cases REGEX "^case_[a-z0-9_]+\\(\\) {$")
foreach(line ${safety_cases})
  string(REGEX REPLACE "^case_([a-z0-9_]+).*" "\\1" name "${line}")
  add_test(NAME safety.${name} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/safety.sh $<TARGET_FILE:spool> ${name})
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS safety.sh)

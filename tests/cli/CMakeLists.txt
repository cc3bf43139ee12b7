# Tests of the spool command line: one ctest test per case_NAME function of cli.sh.
file(STRINGS cli.sh cli_cases REGEX "^case_[a-z0-9_]+\\(\\) {$")
foreach(line ${cli_cases})
  string(REGEX REPLACE "^case_([a-z0-9_]+).*" "\\1" name "${line}")
  add_test(NAME cli.${name} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli.sh $<TARGET_FILE:spool> ${name})
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS cli.sh)

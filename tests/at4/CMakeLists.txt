# The thesis's 4-speed automatic (issue 8): the wet clutch on Rotational
# flanges (check_wet: tests/at4/wet_*.spool) and the powertrain models/at4.spool.
add_executable(check_wet check_wet.c)
target_include_directories(check_wet PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim)
target_link_libraries(check_wet PRIVATE simcheck)
target_compile_options(check_wet PRIVATE -Werror -pedantic)
add_test(NAME at4.wet_clutch COMMAND check_wet $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})
set_tests_properties(at4.wet_clutch PROPERTIES TIMEOUT ${SPOOL_T120} LABELS at4)
file(STRINGS at4.sh at4_cases REGEX "^case_[a-z0-9_]+\\(\\) {$")
foreach(line ${at4_cases})
  string(REGEX REPLACE "^case_([a-z0-9_]+).*" "\\1" c "${line}")
  add_test(NAME at4.${c} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/at4.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR} ${c})
  set_tests_properties(at4.${c} PROPERTIES TIMEOUT ${SPOOL_T600} LABELS at4)
endforeach()
# The whole FTP-75 under CVODE takes about 245 s of one core: with -j the
# suite starts it first (a cost above any other test's seconds), so that it
# runs beside the rest instead of after them.
set_tests_properties(at4.ftp75 PROPERTIES COST 1000)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS at4.sh)

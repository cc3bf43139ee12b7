# spool diff, plot and golden: one ctest test per case_NAME of diff.sh, and
# one per bad input in bad/ (NAME.err beside NAME.csv, NAME.tol or NAME.args).
spool_case_tests(diff.sh TIMEOUT ${SPOOL_T120} ARGS $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})
file(GLOB diff_bad RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/bad CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bad/*.err)
foreach(f ${diff_bad})
  string(REGEX REPLACE "\\.err$" "" c "${f}")
  add_test(NAME diff.bad.${c} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/diff.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR} bad ${c})
endforeach()
# the report in a headless browser (Debian's chromium, scripts/packages.txt); without it, no test
find_program(SPOOL_CHROMIUM NAMES chromium chromium-browser)
if(SPOOL_CHROMIUM)
  add_test(NAME diff.report_browser COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/browser.sh $<TARGET_FILE:spool> ${SPOOL_CHROMIUM})
  # ten page loads of a browser that starts in about 10 s on a loaded machine
  set_tests_properties(diff.report_browser PROPERTIES TIMEOUT ${SPOOL_T300})
endif()
# the reader's fast number parser against strtod, bit for bit
add_executable(parse_exact parse_exact.c)
target_link_libraries(parse_exact PRIVATE spoolcmp)
add_test(NAME diff.parse_exact COMMAND parse_exact ${CMAKE_CURRENT_BINARY_DIR}/parse_exact.csv)

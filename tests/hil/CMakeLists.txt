# The real-time runner, spool rt (tests/hil/hil.sh, hil_client.c): one test per case_NAME function.
spool_case_tests(hil.sh TIMEOUT ${SPOOL_T120} LABELS hil
                 ARGS $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR} ${CMAKE_C_COMPILER})

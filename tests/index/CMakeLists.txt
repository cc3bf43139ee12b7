# Index reduction: constraints between states (ideal gears, planetary sets,
# locked clutches), one test per case_NAME function of index.sh.
spool_case_tests(index.sh TIMEOUT ${SPOOL_T120} ARGS $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})

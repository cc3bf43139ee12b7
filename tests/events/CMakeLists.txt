# Events and held relations (tests/events/events.sh): one test per case_NAME function.
spool_case_tests(events.sh TIMEOUT ${SPOOL_T120} ARGS $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})

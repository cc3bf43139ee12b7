# The real-time step: scheme, partition and stability (tests/rt/rt.sh).
# one test per case_NAME function of rt.sh
spool_case_tests(rt.sh TIMEOUT ${SPOOL_T120} ARGS $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})

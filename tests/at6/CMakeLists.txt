# The 6-speed Lepelletier automatic written as model files only (issue 8):
# models/at6.spool, one ctest per case_NAME of at6.sh.
spool_case_tests(at6.sh TIMEOUT ${SPOOL_T600} LABELS at6 ARGS $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})

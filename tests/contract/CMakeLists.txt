# The generated-code contract of issue 10 (tests/contract/contract.sh): the
# parameter layout with and without --step, no reserved identifiers, static
# helpers, the step's status against a NaN reference (nan_ref.c).
spool_case_tests(contract.sh TIMEOUT ${SPOOL_T120} LABELS contract ARGS $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})

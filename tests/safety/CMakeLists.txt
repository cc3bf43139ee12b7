# Safety of spool run (issue 12): nothing lost, nothing silent. One ctest per case_NAME of safety.sh.
spool_case_tests(safety.sh ARGS $<TARGET_FILE:spool>)

# Tests of the spool command line: one ctest test per case_NAME function of cli.sh.
spool_case_tests(cli.sh ARGS $<TARGET_FILE:spool>)

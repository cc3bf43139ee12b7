# The powertrain library around the gearbox (models/lib/powertrain.spool)
# against closed forms and the thesis's figures; one test per case_NAME of powertrain.sh.
spool_case_tests(powertrain.sh TIMEOUT ${SPOOL_T120} ARGS $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})

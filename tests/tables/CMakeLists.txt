# Table lookups of the generated C (tests/tables/tables.sh): each table's index and
# interpolation bit for bit against the bisection over the whole axis, on synthetic tables
# (lookup.spool) and on the models' checked-in generated C.
spool_case_tests(tables.sh TIMEOUT ${SPOOL_T60} LABELS tables ARGS $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR} ${CMAKE_C_COMPILER})

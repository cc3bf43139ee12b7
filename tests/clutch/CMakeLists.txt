# Clutches that lock and release (models/lib/clutch_lock.spool): check_clutch runs
# tests/clutch/lock_release.spool under CVODE and at the 1 ms real-time step.
add_executable(check_clutch check_clutch.c)
target_include_directories(check_clutch PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim)
target_link_libraries(check_clutch PRIVATE simcheck)
target_compile_options(check_clutch PRIVATE -Werror -pedantic)
add_test(NAME clutch.lock_release COMMAND check_clutch $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})
set_tests_properties(clutch.lock_release PROPERTIES TIMEOUT ${SPOOL_T120} LABELS clutch)
add_test(NAME clutch.fixed_cost
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/fixed_cost.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR} ${CMAKE_C_COMPILER})
set_tests_properties(clutch.fixed_cost PROPERTIES TIMEOUT ${SPOOL_T120} LABELS clutch)

# Thermal library and DCT checks: check_thermal runs tests/thermal/*.spool against closed forms.
add_executable(check_thermal check_thermal.c)
target_include_directories(check_thermal PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim)
target_link_libraries(check_thermal PRIVATE simcheck)
target_compile_options(check_thermal PRIVATE -Werror -pedantic)
add_test(NAME thermal.library COMMAND check_thermal $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})
set_tests_properties(thermal.library PROPERTIES TIMEOUT ${SPOOL_T120} LABELS thermal)
# check_dct: models/dct.spool over the first seconds of the five scenarios of models/data/:
# the energy balance under CVODE and the 1 ms step against CVODE.
add_executable(check_dct check_dct.c)
target_include_directories(check_dct PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim)
target_link_libraries(check_dct PRIVATE simcheck)
target_compile_options(check_dct PRIVATE -Werror -pedantic)
add_test(NAME thermal.dct COMMAND check_dct $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})
set_tests_properties(thermal.dct PROPERTIES TIMEOUT ${SPOOL_T300} LABELS thermal)

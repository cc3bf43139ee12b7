# The thesis's 4-speed automatic (issue 8): the wet clutch on Rotational
# flanges (check_wet: tests/at4/wet_*.spool) and the powertrain models/at4.spool.
add_executable(check_wet check_wet.c)
target_include_directories(check_wet PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim)
target_link_libraries(check_wet PRIVATE simcheck)
target_compile_options(check_wet PRIVATE -Werror -pedantic)
add_test(NAME at4.wet_clutch COMMAND check_wet $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})
set_tests_properties(at4.wet_clutch PROPERTIES TIMEOUT 120 LABELS at4)

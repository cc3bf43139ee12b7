# Unit tests of the compiler's core modules, one executable each.
foreach(t test_units test_diag test_blt test_expr test_stiff test_verify)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}.c)
    add_executable(${t} ${t}.c)
    target_link_libraries(${t} PRIVATE spoolc)
    add_test(NAME unit.${t} COMMAND ${t})
  endif()
endforeach()
# The runtime's result-row number text against printf (csv.c spool_format_10g).
add_executable(test_format10g test_format10g.c)
target_link_libraries(test_format10g PRIVATE spoolrt m)
add_test(NAME unit.test_format10g COMMAND test_format10g)
set_tests_properties(unit.test_format10g PROPERTIES TIMEOUT ${SPOOL_T30})

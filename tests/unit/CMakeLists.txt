# Unit tests of the compiler's core modules, one executable each.
foreach(t test_units test_diag test_blt test_expr test_stiff test_verify)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}.c)
    add_executable(${t} ${t}.c)
    target_link_libraries(${t} PRIVATE spoolc)
    add_test(NAME unit.${t} COMMAND ${t})
  endif()
endforeach()

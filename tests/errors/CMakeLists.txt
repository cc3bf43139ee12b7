# The diagnostics corpus: one test per NAME.spool, comparing the standard error
# of `spool check NAME.spool` with NAME.err (run.sh); and mutate.sh, which feeds
# the compiler damaged copies of the examples and expects no crash or hang.
file(GLOB error_cases CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.spool)
foreach(path ${error_cases})
  get_filename_component(name ${path} NAME_WE)
  add_test(NAME errors.${name}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run.sh $<TARGET_FILE:spool> ${CMAKE_CURRENT_SOURCE_DIR} ${name})
  set_tests_properties(errors.${name} PROPERTIES TIMEOUT ${SPOOL_T30})
endforeach()

add_executable(spool_mutate mutate.c)
add_test(NAME errors.mutate
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/mutate.sh $<TARGET_FILE:spool> $<TARGET_FILE:spool_mutate>
                 ${PROJECT_SOURCE_DIR} 200 1)
set_tests_properties(errors.mutate PROPERTIES TIMEOUT ${SPOOL_T120})

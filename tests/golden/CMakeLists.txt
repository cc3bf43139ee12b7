# Golden stage dumps (--dump-ast, --dump-flat, --dump-blt) of every model in
# examples/ and models/, globbed when the test runs; see README.md.
add_test(NAME golden.dumps
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})
set_tests_properties(golden.dumps PROPERTIES TIMEOUT ${SPOOL_T60})

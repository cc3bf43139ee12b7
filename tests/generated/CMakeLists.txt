# generated/ must be exactly what the compiler emits today, and must compile with -Werror.
add_test(NAME generated.up_to_date
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})

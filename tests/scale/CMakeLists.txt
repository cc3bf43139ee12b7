# Generated code of a large model: functions of bounded size that compute
# what the unparted ones did (tests/scale/scale.sh; bench/scale.sh measures).
add_test(NAME scale.chain_parts COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/scale.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})
set_tests_properties(scale.chain_parts PROPERTIES TIMEOUT ${SPOOL_T60} LABELS scale)
# A Newton block above the dense bound (NEWTON_MAX) is an error, at the bound it is emitted.
add_test(NAME scale.newton_max COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/newton_max.sh $<TARGET_FILE:spool>)
set_tests_properties(scale.newton_max PROPERTIES TIMEOUT ${SPOOL_T30})

# A large model's forward-sensitivity Jacobian takes its columns in chunks within its stack bound.
add_test(NAME scale.jac_chunks COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/jac_chunks.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})
set_tests_properties(scale.jac_chunks PROPERTIES TIMEOUT ${SPOOL_T60} LABELS scale)

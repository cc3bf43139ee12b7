# The real-time plan: the report's pivot check and the emitted step read one
# plan (rtplan.c); check.sh compares them on models of different block
# structure: the rig (one block of 5 with unit pivots), four rigs (four
# blocks), the DCT (one block of 11), the AT4 (the sensitivity-based step).
foreach(pair "rig:models/clutch_rig.spool:1" "four_rigs:models/four_rigs.spool:4" "dct:models/dct.spool:1"
             "at4:models/at4.spool:1")
  string(REPLACE ":" ";" parts ${pair})
  list(GET parts 0 name)
  list(GET parts 1 model)
  list(GET parts 2 nb)
  add_test(NAME rtplan.${name} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR} ${model} ${nb})
  set_tests_properties(rtplan.${name} PROPERTIES TIMEOUT ${SPOOL_T120} LABELS rtplan)
endforeach()
add_test(NAME rtplan.stable_names COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/stable.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})
set_tests_properties(rtplan.stable_names PROPERTIES TIMEOUT ${SPOOL_T60} LABELS rtplan)
add_test(NAME rtplan.verify_same COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/verify_same.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})
set_tests_properties(rtplan.verify_same PROPERTIES TIMEOUT ${SPOOL_T60} LABELS rtplan)

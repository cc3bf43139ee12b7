# The real-time step: scheme, partition and stability (tests/rt/rt.sh).
foreach(c implicit reduced spool_mapping rig_stability rig_accuracy rig_fine rig_annotated straight_line newton_path pivots)
  add_test(NAME rt.${c} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/rt.sh $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR} ${c})
  set_tests_properties(rt.${c} PROPERTIES TIMEOUT 120)
endforeach()

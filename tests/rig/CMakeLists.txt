# Clutch-fill rig checks: models/clutch_rig.spool and models/four_rigs.spool under CVODE against
# what thesis §4.2 reports (tracking within 0.2 bar, 0.7 mm fill travel, peak flow below 4 L/min)
# and eq. 2.6 (16.2 cm3/rev). Arguments: the spool binary and the source tree. Uses simcheck
# from tests/sim.
foreach(t fill four)
  add_executable(rig_${t} rig_${t}.c)
  target_link_libraries(rig_${t} PRIVATE simcheck)
  target_include_directories(rig_${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim)
  target_compile_options(rig_${t} PRIVATE -Werror -pedantic)
  add_test(NAME rig.${t} COMMAND rig_${t} $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})
  set_tests_properties(rig.${t} PROPERTIES TIMEOUT ${SPOOL_T120} LABELS rig)
endforeach()

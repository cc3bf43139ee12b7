# The project's model regression tests: each model's result against its golden
# CSV with spool golden, through the module users include (cmake/SpoolGolden.cmake).
# After a change that moves a result on purpose: cmake --build build --target
# spool-update-goldens, then read what it printed and the diff of golden/.
include(${PROJECT_SOURCE_DIR}/cmake/SpoolGolden.cmake)
set(cvode --rtol 1e-8 --atol 1e-10 --stop 2 --sample 10ms)
foreach(m mass_spring orifice_drain series_orifices)
  spool_add_golden_test(NAME model.${m} MODEL ${PROJECT_SOURCE_DIR}/examples/${m}.spool
                        GOLDEN golden/${m}.csv TOL cvode.tol ARGS ${cvode})
endforeach()
spool_add_golden_test(NAME model.clutch_rig MODEL ${PROJECT_SOURCE_DIR}/models/clutch_rig.spool
                      GOLDEN golden/clutch_rig.csv TOL cvode.tol ARGS ${cvode})
# The real-time step at 1 ms against the same CVODE golden, inside the rig's
# tolerances for the step (models/clutch_rig_rt.tol; issue 3's 1 % NRMSE).
spool_add_golden_test(NAME model.clutch_rig_rt MODEL ${PROJECT_SOURCE_DIR}/models/clutch_rig.spool
                      GOLDEN golden/clutch_rig.csv TOL ${PROJECT_SOURCE_DIR}/models/clutch_rig_rt.tol NO_UPDATE
                      ARGS --solver rt --step 1ms --stop 2 --sample 10ms)

# A user's regression suite for Spool models: each test runs a model and compares
# its result with a golden CSV (cmake/SpoolGolden.cmake, docs/regression.md).
#   cmake -S . -B build -DSPOOL_ROOT=/path/to/spool [-DSPOOL_EXECUTABLE=/path/to/spool]
#   ctest --test-dir build                      # the regression tests
#   cmake --build build --target spool-update-goldens   # accept new results
cmake_minimum_required(VERSION 3.18)
project(tank_regression NONE)                     # no compiler of its own: spool builds the simulators

set(SPOOL_ROOT "${CMAKE_CURRENT_LIST_DIR}/../.." CACHE PATH "Spool's source tree (holds cmake/SpoolGolden.cmake)")
list(APPEND CMAKE_MODULE_PATH "${SPOOL_ROOT}/cmake")
include(SpoolGolden)
enable_testing()

# The tank at its nominal outlet, and with a smaller one (a variant of the same model).
spool_add_golden_test(NAME tank_nominal MODEL tank.spool GOLDEN golden/tank_nominal.csv
                      TOL tank.tol ARGS --stop 20 --sample 0.1)
spool_add_golden_test(NAME tank_small_outlet MODEL tank.spool GOLDEN golden/tank_small_outlet.csv
                      TOL tank.tol ARGS --stop 20 --sample 0.1 --set A_out=0.5e-4)

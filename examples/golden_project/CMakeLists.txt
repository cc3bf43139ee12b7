# A user's regression suite for Spool models: each test runs a model and compares
# its result with a golden CSV (cmake/SpoolGolden.cmake, docs/regression.md).
#   cmake -S . -B build -DSpool_DIR=/path/to/spool/cmake [-DSPOOL_EXECUTABLE=/path/to/spool]
#   ctest --test-dir build                      # the regression tests
#   cmake --build build --target spool-update-goldens   # accept new results
cmake_minimum_required(VERSION 3.18)
project(tank_regression NONE)                     # no compiler of its own: spool builds the simulators

# Spool's CMake package: spool_add_golden_test. Without find_package the module
# can be included directly: list(APPEND CMAKE_MODULE_PATH /path/to/spool/cmake),
# include(SpoolGolden).
find_package(Spool REQUIRED)
enable_testing()

# The tank at its nominal outlet, and with a smaller one (a variant of the same model).
spool_add_golden_test(NAME tank_nominal MODEL tank.spool GOLDEN golden/tank_nominal.csv
                      TOL tank.tol ARGS --stop 20 --sample 0.1)
spool_add_golden_test(NAME tank_small_outlet MODEL tank.spool GOLDEN golden/tank_small_outlet.csv
                      TOL tank.tol ARGS --stop 20 --sample 0.1 --set A_out=0.5e-4)

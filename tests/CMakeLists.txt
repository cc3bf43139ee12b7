# Tests: unit tests of the symbolic core, runtime tests, golden stage dumps,
# diagnostics corpus, simulation checks. Everything is registered with ctest.
add_subdirectory(unit)
add_subdirectory(runtime)

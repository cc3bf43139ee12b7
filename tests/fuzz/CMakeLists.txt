# The front end under libFuzzer (issue 12). With SPOOL_FUZZ (a clang build that
# tests/fuzz/fuzz.sh configures in BUILD/fuzz) the target spool_fuzz; in the
# ordinary build, when clang is installed, the test fuzz.frontend that makes
# that build and runs the target for 60 s over a seed corpus of models/,
# examples/ and tests/errors/. Without clang there is no such test.
if(SPOOL_FUZZ)
  add_executable(spool_fuzz fuzz_frontend.c)
  target_link_libraries(spool_fuzz PRIVATE spoolc)
  target_link_options(spool_fuzz PRIVATE -fsanitize=fuzzer)
  return()
endif()
find_program(SPOOL_CLANG NAMES clang clang-14 clang-15 clang-16)
if(SPOOL_CLANG)
  execute_process(COMMAND ${CMAKE_COMMAND} -E echo "int LLVMFuzzerTestOneInput(const char *d, unsigned long n) { (void)d; return (int)n * 0; }"
                  OUTPUT_FILE ${CMAKE_CURRENT_BINARY_DIR}/probe.c)
  execute_process(COMMAND ${SPOOL_CLANG} -fsanitize=fuzzer ${CMAKE_CURRENT_BINARY_DIR}/probe.c
                          -o ${CMAKE_CURRENT_BINARY_DIR}/probe
                  RESULT_VARIABLE spool_fuzz_probe OUTPUT_QUIET ERROR_QUIET)
  if(spool_fuzz_probe EQUAL 0)
    add_test(NAME fuzz.frontend
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/fuzz.sh ${SPOOL_CLANG} ${PROJECT_SOURCE_DIR}
                     ${CMAKE_CURRENT_BINARY_DIR} 60)
    # the build (about a minute) and the 60 s run
    set_tests_properties(fuzz.frontend PROPERTIES TIMEOUT ${SPOOL_T600})
  endif()
endif()

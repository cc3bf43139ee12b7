# Runtime tests: hand-written models that fill SpoolModel the way generated code will,
# run through spool_main and checked against closed forms and SUNDIALS' printed output.
set(RUNTIME_TEST_MODELS model_spring.c model_lag.c model_zoh.c model_roberts.c model_clock.c)

add_executable(test_runtime test_runtime.c harness.c ${RUNTIME_TEST_MODELS})
target_link_libraries(test_runtime PRIVATE spoolrt spoolcmp m)   # spoolcmp: the CSV reader

# one ctest entry per case; `test_runtime` alone runs them all
set(RUNTIME_TEST_CASES
  cvode_spring cvode_events rk4_order euler_order fixed_events rt
  input_interp input_defaults input_cvode csv_errors row_text atomic_output cli
  every_block algebraic roberts jacobians)
foreach(c ${RUNTIME_TEST_CASES})
  add_test(NAME runtime.${c} COMMAND test_runtime ${c})
  set_tests_properties(runtime.${c} PROPERTIES TIMEOUT ${SPOOL_T60})
endforeach()

# A linked simulator, as `spool run` builds one: main() is spool_main.
add_executable(spring_sim sim_main.c model_spring.c)
target_link_libraries(spring_sim PRIVATE spoolrt)
add_test(NAME runtime.sim_help COMMAND spring_sim --help)
set_tests_properties(runtime.sim_help PROPERTIES PASS_REGULAR_EXPRESSION "usage: [^\n]*spring_sim \\[options\\]")
add_test(NAME runtime.sim_list COMMAND spring_sim --list)
set_tests_properties(runtime.sim_list PROPERTIES
  PASS_REGULAR_EXPRESSION "parameters \\(4\\):\n  omega +rad/s +10 ")
add_test(NAME runtime.sim_stdout COMMAND spring_sim --stop 10ms --sample 5ms --no-progress)
set_tests_properties(runtime.sim_stdout PROPERTIES
  PASS_REGULAR_EXPRESSION "^time,x,crossings\n0,1,0\n0\\.005,0\\.998[0-9]*,0\n0\\.01,0\\.995[0-9]*,0\n$")
add_test(NAME runtime.sim_bad_option COMMAND spring_sim --frobnicate)
set_tests_properties(runtime.sim_bad_option PROPERTIES WILL_FAIL TRUE)

# Simulation checks: each program runs `spool run` on a model, reads the CSV and compares it with
# a closed form or a published reference at a stated tolerance. Arguments: the spool binary and
# the source tree; everything they write goes to a mkdtemp directory.
add_library(simcheck STATIC simcheck.c)
target_link_libraries(simcheck PUBLIC spoolcmp m)     # spoolcmp: the CSV reader of spool diff
target_compile_options(simcheck PRIVATE -Werror -pedantic)

foreach(t robertson mass_spring orifice_drain inputs output sampled lang steady_start rig_steady)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim_${t}.c)
    add_executable(sim_${t} sim_${t}.c)
    target_link_libraries(sim_${t} PRIVATE simcheck)
    target_compile_options(sim_${t} PRIVATE -Werror -pedantic)
    add_test(NAME sim.${t} COMMAND sim_${t} $<TARGET_FILE:spool> ${PROJECT_SOURCE_DIR})
    # spool run builds a simulator with the C compiler: a few seconds per check
    set_tests_properties(sim.${t} PROPERTIES TIMEOUT ${SPOOL_T120} LABELS sim)
  endif()
endforeach()

# Without Debian's libsundials-dev documentation there is no reference output to compare with.
if(TEST sim.robertson)
  set_tests_properties(sim.robertson PROPERTIES SKIP_RETURN_CODE 77)
endif()

# SpoolGolden.cmake: golden-output regression tests of Spool models, as ctest tests.
#
#   list(APPEND CMAKE_MODULE_PATH /path/to/spool/cmake)
#   include(SpoolGolden)
#   enable_testing()
#   spool_add_golden_test(NAME MODEL model.spool GOLDEN ref.csv
#                         [TOL file.tol] [INCLUDE dir...] [NO_UPDATE] [ARGS run-option...])
#
# Each call adds the test NAME: `spool golden MODEL GOLDEN --tol TOL ARGS...`, which
# runs the model (ARGS are spool run's options: --stop, --sample, --set, --solver ...),
# compares the result with GOLDEN inside the tolerance tube (docs/regression.md) and
# fails naming each signal outside it; a report of the failing signals is written to
# BUILD_DIR/NAME-report/index.html. Relative paths are taken from the calling
# CMakeLists.txt's directory. It also adds the target NAME-update (and all of them
# under spool-update-goldens), which rewrites GOLDEN from the model's new result and
# prints what changed: `cmake --build . --target spool-update-goldens`.
#
# The spool command: SPOOL_EXECUTABLE if set (a path, or in Spool's own build the
# target spool), else the spool found on PATH.
include_guard(GLOBAL)

if(NOT SPOOL_EXECUTABLE)
  if(TARGET spool)
    set(SPOOL_EXECUTABLE $<TARGET_FILE:spool>)
  else()
    find_program(SPOOL_EXECUTABLE spool DOC "the spool command (Spool's model compiler)")
    if(NOT SPOOL_EXECUTABLE)
      message(FATAL_ERROR "SpoolGolden: spool not found; set SPOOL_EXECUTABLE to the spool command")
    endif()
  endif()
endif()

if(NOT TARGET spool-update-goldens)
  add_custom_target(spool-update-goldens COMMENT "Spool golden files rewritten from the models")
endif()

function(spool_add_golden_test)
  cmake_parse_arguments(PARSE_ARGV 0 SG "NO_UPDATE" "NAME;MODEL;GOLDEN;TOL" "INCLUDE;ARGS")
  foreach(req NAME MODEL GOLDEN)
    if(NOT SG_${req})
      message(FATAL_ERROR "spool_add_golden_test: ${req} is required")
    endif()
  endforeach()
  if(SG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "spool_add_golden_test(${SG_NAME}): unexpected arguments '${SG_UNPARSED_ARGUMENTS}' (run options go after ARGS)")
  endif()
  get_filename_component(model "${SG_MODEL}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
  get_filename_component(golden "${SG_GOLDEN}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
  if(NOT EXISTS "${model}")
    message(FATAL_ERROR "spool_add_golden_test(${SG_NAME}): no model ${model}")
  endif()
  set(cmd "${SPOOL_EXECUTABLE}" golden "${model}" "${golden}")
  if(SG_TOL)
    get_filename_component(tol "${SG_TOL}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
    list(APPEND cmd --tol "${tol}")
  endif()
  foreach(dir IN LISTS SG_INCLUDE)
    get_filename_component(dir "${dir}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
    list(APPEND cmd -I "${dir}")
  endforeach()
  list(APPEND cmd ${SG_ARGS})
  add_test(NAME ${SG_NAME} COMMAND ${cmd} --report "${CMAKE_CURRENT_BINARY_DIR}/${SG_NAME}-report")
  set_tests_properties(${SG_NAME} PROPERTIES LABELS spool-golden)
  # NO_UPDATE: the golden is another test's (a real-time run against the
  # CVODE golden): rewriting it from this run would replace the reference
  if(NOT SG_NO_UPDATE)
    add_custom_target(${SG_NAME}-update COMMAND ${cmd} --update VERBATIM
                      COMMENT "spool golden --update: ${SG_GOLDEN}")
    add_dependencies(spool-update-goldens ${SG_NAME}-update)
  endif()
endfunction()

# The spool command: front end, analysis, emitter.
FLEX_TARGET(spool_lexer lexer.l ${CMAKE_CURRENT_BINARY_DIR}/lexer.c
            DEFINES_FILE ${CMAKE_CURRENT_BINARY_DIR}/lexer.h)
BISON_TARGET(spool_parser parser.y ${CMAKE_CURRENT_BINARY_DIR}/parser.c
             DEFINES_FILE ${CMAKE_CURRENT_BINARY_DIR}/parser.h)
ADD_FLEX_BISON_DEPENDENCY(spool_lexer spool_parser)

# Everything but main.c, so unit tests and the fuzz target link the same code. The result CSV
# reader of spool diff (compare/table.c) is here too, for verify.c: spoolcmp links spoolc.
find_package(Threads REQUIRED)                    # table_read_two reads two files at once
add_library(spoolc STATIC
  arena.c diag.c units.c ast.c parse.c
  ${FLEX_spool_lexer_OUTPUTS} ${BISON_spool_parser_OUTPUTS}
  sema.c flatten.c alias.c index.c expr.c blt.c schedule.c stiff.c rtplan.c emit.c driver.c
  options.c report.c verify.c fmu.c ${PROJECT_SOURCE_DIR}/compare/table.c)
target_include_directories(spoolc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(spoolc PRIVATE ${PROJECT_SOURCE_DIR}/compare)
target_link_libraries(spoolc PUBLIC Threads::Threads)
# LAPACK: eigenvalues and singular values of the sampled Jacobians (stiff.c)
target_link_libraries(spoolc PUBLIC LAPACK::LAPACK m)
# libzip: the archive of spool fmu (fmu.c)
target_include_directories(spoolc PRIVATE ${LIBZIP_INCLUDE_DIR})
target_link_libraries(spoolc PUBLIC ${LIBZIP_LIBRARY})
# flex output trips -Wunused-function and friends; keep our own files strict
set_source_files_properties(${FLEX_spool_lexer_OUTPUTS} PROPERTIES COMPILE_OPTIONS "-Wno-unused-function;-Wno-sign-compare")

add_executable(spool main.c)
target_link_libraries(spool PRIVATE spoolcmp spoolc)
# Where `spool run` finds the runtime to link a simulator with.
# The simulator `spool run` builds runs on this machine only, so it may use
# this machine's instruction set; and no generated code reads errno, so
# sqrt and friends may be inlined (the results are the same bits: C99 mode
# contracts no a*b+c into an FMA). The FTP-75's 1 ms run took 11 % less
# wall time so (docs/library.md). SPOOL_SIM_NATIVE=OFF for a simulator that
# runs elsewhere too. spool fmu's shared library never takes -march=native.
include(CheckCCompilerFlag)
option(SPOOL_SIM_NATIVE "spool run builds its simulator with -march=native" ON)
set(SPOOL_SIM_OPT "")
check_c_compiler_flag(-fno-math-errno SPOOL_HAVE_NO_MATH_ERRNO)
if(SPOOL_HAVE_NO_MATH_ERRNO)
  string(APPEND SPOOL_SIM_OPT " -fno-math-errno")
endif()
if(SPOOL_SIM_NATIVE)
  check_c_compiler_flag(-march=native SPOOL_HAVE_MARCH_NATIVE)
  if(SPOOL_HAVE_MARCH_NATIVE)
    string(APPEND SPOOL_SIM_OPT " -march=native")
  endif()
endif()
string(STRIP "${SPOOL_SIM_OPT}" SPOOL_SIM_OPT)
target_compile_definitions(spoolc PRIVATE
  SPOOL_SIM_OPT="${SPOOL_SIM_OPT}"
  SPOOL_RUNTIME_INCLUDE="${PROJECT_SOURCE_DIR}/runtime"
  SPOOL_RUNTIME_LIB="$<TARGET_FILE:spoolrt>"
  SPOOL_SUNDIALS_LIBS="$<TARGET_LINKER_FILE:SUNDIALS::cvode_shared> $<TARGET_LINKER_FILE:SUNDIALS::nvecserial_shared> $<TARGET_LINKER_FILE:SUNDIALS::sunmatrixdense_shared> $<TARGET_LINKER_FILE:SUNDIALS::sunlinsoldense_shared> $<TARGET_LINKER_FILE:SUNDIALS::sunmatrixsparse_shared> $<TARGET_LINKER_FILE:SUNDIALS::sunlinsolklu_shared>"
  SPOOL_CC="${CMAKE_C_COMPILER}"
  # a sanitizer-built runtime needs the sanitizer runtime in the simulator too
  SPOOL_SIM_FLAGS="$<$<BOOL:${SPOOL_SANITIZE}>:-fsanitize=address,undefined>")
add_dependencies(spool spoolrt)

# Tests: unit tests of the symbolic core, runtime tests, golden stage dumps,
# diagnostics corpus, simulation checks. Everything is registered with ctest.
foreach(dir unit runtime cli golden errors sim rig rt events generated)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

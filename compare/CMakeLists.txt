# The comparison of results: spool diff, plot and golden (compare.h).
find_package(Threads REQUIRED)                    # the two files read, and the signals compared, two at a time
# table.c, the reader, is compiled into spoolc (compiler/CMakeLists.txt), which verify.c shares
add_library(spoolcmp STATIC tolerance.c tube.c plot.c html.c cmd.c)
target_include_directories(spoolcmp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(spoolcmp PUBLIC spoolc Threads::Threads m)

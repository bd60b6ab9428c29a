# The real-time executive: overrun policy and budget (fake clock), timing histograms, the
# real-time settings and their fallback (fake system calls), zero allocations with timing on,
# the Linux clock (drivers/clock).
# Fast and never timing-sensitive: every clock is fake except two 20 ms real-time runs whose
# figures are not checked, and the Linux clock's few ms of sleeps (only lower bounds checked).
add_executable(exec_tests histogram_test.cpp executive_test.cpp realtime_test.cpp alloc_test.cpp monotonic_clock_test.cpp)
target_link_libraries(exec_tests PRIVATE ddmr_host ddmr_alloc_counter GTest::gtest_main)
gtest_discover_tests(exec_tests)
target_compile_definitions(exec_tests PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

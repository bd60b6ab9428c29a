add_executable(sim_tests
  plant_test.cpp
  closed_loop_test.cpp
  supervisor_cycle_test.cpp
  latency_compensation_test.cpp
  reference_source_test.cpp
  stop_start_test.cpp
  live_closed_loop_test.cpp
)
target_link_libraries(sim_tests PRIVATE ddmr_sim ddmr_host GTest::gtest_main)
target_compile_definitions(sim_tests PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(sim_tests)

# The zero-allocation proof: its own binary, so the counting allocator sees everything.
add_executable(alloc_tests alloc_test.cpp)
target_link_libraries(alloc_tests PRIVATE ddmr_sim ddmr_host ddmr_alloc_counter GTest::gtest_main)
gtest_discover_tests(alloc_tests)

add_executable(core_tests
  theorem1_test.cpp
  model_test.cpp
  odometry_trajectory_test.cpp
  dynamic_test.cpp
  estimator_test.cpp
  kinematic_test.cpp
  spsc_ring_test.cpp
  supervisor_test.cpp
  time_scaling_test.cpp
  live_test.cpp
)
target_link_libraries(core_tests PRIVATE ddmr_firmware GTest::gtest_main)
gtest_discover_tests(core_tests)

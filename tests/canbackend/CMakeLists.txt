add_executable(canbackend_test can_config_test.cpp can_backend_test.cpp)
target_link_libraries(canbackend_test PRIVATE ddmr_can_config ddmr_can_backend GTest::gtest_main)
target_compile_definitions(canbackend_test PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(canbackend_test)

# Needs a real CAN stack (vcan): skips itself without one; run under tests/hil/can-run.
add_executable(canbackend_vcan_test vcan_backend_test.cpp)
target_link_libraries(canbackend_vcan_test PRIVATE ddmr_can_backend ddmr_linux_clock ddmr_alloc_counter Threads::Threads GTest::gtest_main)
gtest_discover_tests(canbackend_vcan_test)

# The preflight's judging (`ddmr check`) on scripted buses: the rows of each situation.
add_executable(preflight_check_test preflight_check_test.cpp)
target_link_libraries(preflight_check_test PRIVATE ddmr_preflight_check ddmr_odrive_descriptor GTest::gtest_main)
gtest_discover_tests(preflight_check_test)

add_executable(odrive_test protocol_test.cpp driver_test.cpp alloc_test.cpp)
target_link_libraries(odrive_test PRIVATE ddmr_odrive ddmr_alloc_counter GTest::gtest_main)
gtest_discover_tests(odrive_test)

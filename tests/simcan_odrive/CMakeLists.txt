# The simulated ODrive drives (sim/can/src/odrive_emulator.cpp): frame by frame, then the real
# OdriveWheelDrives and the firmware's cycle against them in co-simulation (LoopbackBus + CoSimClock).
set(_simcan_odrive_src ${PROJECT_SOURCE_DIR}/sim/can/src)  # the emulator's private header

add_executable(simcan_odrive_test emulator_test.cpp cosim_driver_test.cpp closed_loop_test.cpp stop_over_can_test.cpp
  preflight_cosim_test.cpp)
target_include_directories(simcan_odrive_test PRIVATE ${_simcan_odrive_src})
target_link_libraries(simcan_odrive_test PRIVATE ddmr_sim_can ddmr_odrive ddmr_host ddmr_can_config GTest::gtest_main)
target_compile_definitions(simcan_odrive_test PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(simcan_odrive_test)

# Zero allocations in the co-simulated cycles: its own binary, so the counting allocator sees everything.
add_executable(simcan_odrive_alloc_test alloc_test.cpp)
target_include_directories(simcan_odrive_alloc_test PRIVATE ${_simcan_odrive_src})
target_link_libraries(simcan_odrive_alloc_test PRIVATE ddmr_sim_can ddmr_odrive ddmr_host ddmr_can_config
                      ddmr_alloc_counter GTest::gtest_main)
target_compile_definitions(simcan_odrive_alloc_test PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(simcan_odrive_alloc_test)

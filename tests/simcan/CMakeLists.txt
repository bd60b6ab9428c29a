# The simulated CiA 402 drives (sim/can/src/cia402_emulator.cpp): frame by frame against
# hand-written frames, then the real Cia402WheelDrives driver against them in one process
# (LoopbackBus + SimNode + CoSimClock), and the firmware's cycle closed over both.
if(NOT TARGET ddmr_cia402 OR NOT EXISTS ${PROJECT_SOURCE_DIR}/sim/can/src/cia402_emulator.cpp)
  return()
endif()

add_executable(simcan_tests
  emulator_test.cpp
  cosim_test.cpp
  closed_loop_test.cpp)
target_link_libraries(simcan_tests PRIVATE ddmr_sim_can ddmr_cia402 ddmr_host ddmr_can_config GTest::gtest_main)
target_include_directories(simcan_tests PRIVATE ${PROJECT_SOURCE_DIR}/sim/can/src)  # the emulator's private header
target_compile_definitions(simcan_tests PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(simcan_tests)

# Separate binary: the allocation counter interposes malloc for the whole process.
add_executable(simcan_alloc_tests alloc_test.cpp)
target_link_libraries(simcan_alloc_tests PRIVATE ddmr_sim_can ddmr_cia402 ddmr_host ddmr_can_config ddmr_alloc_counter
  GTest::gtest_main)
target_include_directories(simcan_alloc_tests PRIVATE ${PROJECT_SOURCE_DIR}/sim/can/src)
target_compile_definitions(simcan_alloc_tests PRIVATE DDMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(simcan_alloc_tests)

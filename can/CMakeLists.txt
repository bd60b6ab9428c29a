# The CAN contract (ddmr/can/): the frame, the bus interface the drivers are handed, and two
# in-process buses (the loopback the simulated drives sit on, the scripted fake of the tests).
# Header only; the floor of drivers/ and sim/ (docs/architecture.md).
add_library(ddmr_can_frame INTERFACE)
target_include_directories(ddmr_can_frame INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

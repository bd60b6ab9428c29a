# ODrive CAN Simple: pure protocol codecs (shared with the simulated drives) and the
# hal::WheelDrives driver.
add_library(ddmr_odrive_protocol STATIC src/protocol.cpp)
target_include_directories(ddmr_odrive_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_odrive_protocol PUBLIC ddmr_can_frame)

add_library(ddmr_odrive STATIC src/config.cpp src/odrive_wheel_drives.cpp)
target_include_directories(ddmr_odrive PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_odrive PUBLIC ddmr_odrive_protocol ddmr_hal ddmr_can_frame)

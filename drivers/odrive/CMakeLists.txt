# ODrive CAN Simple: pure protocol codecs (shared with the simulated drives) and the
# hal::WheelDrives driver.
add_library(ddmr_odrive_protocol STATIC src/protocol.cpp)
target_include_directories(ddmr_odrive_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_odrive_protocol PUBLIC ddmr_can_frame)

add_library(ddmr_odrive STATIC src/config.cpp src/odrive_wheel_drives.cpp)
target_include_directories(ddmr_odrive PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_odrive PUBLIC ddmr_odrive_protocol ddmr_drive_supervision ddmr_hal ddmr_can_frame)

# Its entry of the protocol table (drivers/backend/src/protocols.cpp).
add_library(ddmr_odrive_descriptor STATIC src/descriptor.cpp src/preflight.cpp)
target_link_libraries(ddmr_odrive_descriptor PUBLIC ddmr_odrive ddmr_protocol_api ddmr_settings)
set_property(GLOBAL APPEND PROPERTY DDMR_PROTOCOL_LIBRARIES ddmr_odrive_descriptor)

# CANopen CiA 402 wheel drives: pure protocol codecs, SDO client, PDO layout, the driver.
add_library(ddmr_cia402 STATIC
  src/protocol.cpp
  src/sdo_client.cpp
  src/layout.cpp
  src/config.cpp
  src/bus_load.cpp
  src/driver.cpp)
target_include_directories(ddmr_cia402 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_cia402 PUBLIC ddmr_drive_supervision ddmr_can_frame ddmr_hal)

# The `can.cia402:` YAML section parser (start-up only; tools::YamlMap from ddmr_settings).
add_library(ddmr_cia402_config STATIC src/config_yaml.cpp)
target_link_libraries(ddmr_cia402_config PUBLIC ddmr_cia402 ddmr_settings)

# Its entry of the protocol table (drivers/backend/src/protocols.cpp).
add_library(ddmr_cia402_descriptor STATIC src/descriptor.cpp src/preflight.cpp)
target_link_libraries(ddmr_cia402_descriptor PUBLIC ddmr_cia402 ddmr_cia402_config ddmr_protocol_api)
set_property(GLOBAL APPEND PROPERTY DDMR_PROTOCOL_LIBRARIES ddmr_cia402_descriptor)

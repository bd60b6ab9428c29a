# The protocol table's types (ddmr/drivers/protocol.hpp: CanBackendConfig, ProtocolDescriptor),
# header only, for the protocol folders that define descriptors.
add_library(ddmr_protocol_api INTERFACE)
target_include_directories(ddmr_protocol_api INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_protocol_api INTERFACE ddmr_can_frame ddmr_hal)

# The CAN wheel-drive backend: the protocol table (src/protocols.cpp, one line per protocol),
# the factory (socket + link + the protocol's driver) and the bus budget. Every protocol folder
# adds its descriptor library to the DDMR_PROTOCOL_LIBRARIES global property.
get_property(_protocol_libs GLOBAL PROPERTY DDMR_PROTOCOL_LIBRARIES)
add_library(ddmr_can_backend STATIC src/can_backend.cpp src/protocols.cpp)
target_include_directories(ddmr_can_backend PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_can_backend PUBLIC ddmr_protocol_api ${_protocol_libs} ddmr_socketcan ddmr_hal ddmr_can_frame PRIVATE ddmr_linux_clock)

# The `can:` YAML section parser (ddmr/drivers/can_config.hpp), start-up only.
add_library(ddmr_can_config STATIC src/can_config.cpp)
target_include_directories(ddmr_can_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_can_config PUBLIC ddmr_can_backend ddmr_settings)

# The preflight's judging (ddmr/drivers/preflight_check.hpp): what `ddmr check` heard against what
# the configuration expects, from any can::CanListener (tests: scripted frames).
add_library(ddmr_preflight_check STATIC src/preflight_check.cpp)
target_link_libraries(ddmr_preflight_check PUBLIC ddmr_can_backend ddmr_socketcan)

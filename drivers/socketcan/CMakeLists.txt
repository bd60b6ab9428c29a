# Raw SocketCAN transport (can::CanBus) and link configuration (libsocketcan).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSOCKETCAN REQUIRED IMPORTED_TARGET libsocketcan)

add_library(ddmr_socketcan STATIC
  src/error_frame.cpp
  src/socketcan_bus.cpp
  src/link_control.cpp
  src/listen_socket.cpp
)
target_include_directories(ddmr_socketcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_socketcan PUBLIC ddmr_can_frame PRIVATE ddmr_linux_clock PkgConfig::LIBSOCKETCAN)

# The application library (config, runner, I/O) and the `ddmr` executable.
add_library(ddmr_app STATIC
  ${CMAKE_CURRENT_LIST_DIR}/src/app_config.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/app_keys.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/runner.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/compare.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/realtime.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/live.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/board_header.cpp
)
target_include_directories(ddmr_app PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include)
target_link_libraries(ddmr_app PUBLIC ddmr_firmware ddmr_sim ddmr_yaml ddmr_linux_clock Threads::Threads ddmr_dds_api)
target_compile_definitions(ddmr_app PRIVATE DDMR_HAVE_DDS=$<BOOL:${DDMR_HAVE_DDS}>)  # dds.enabled refused without it

# The command line of every verb (tools/cli.hpp), on CLI11 (Debian libcli11-dev, header-only):
# its own library so that only one source file compiles CLI11, and the tests parse in-process.
# Links the CAN backend for the protocol names.
find_package(CLI11 2.1 REQUIRED CONFIG)
add_library(ddmr_cli STATIC ${CMAKE_CURRENT_LIST_DIR}/src/cli.cpp)
target_link_libraries(ddmr_cli PUBLIC ddmr_app ddmr_can_backend PRIVATE CLI11::CLI11)

option(DDMR_COUNT_ALLOCATIONS "Build the allocation counter into ddmr (the summary reports allocations per run)" ON)
add_executable(ddmr ${CMAKE_CURRENT_LIST_DIR}/src/main.cpp ${CMAKE_CURRENT_LIST_DIR}/src/backends.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/sim_node_main.cpp ${CMAKE_CURRENT_LIST_DIR}/src/bench_main.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/check_main.cpp)
target_link_libraries(ddmr PRIVATE ddmr_cli ddmr_app ddmr_can_config ddmr_can_backend ddmr_sim_can ddmr_dds_tools)
target_compile_definitions(ddmr PRIVATE DDMR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config" DDMR_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
if(DDMR_COUNT_ALLOCATIONS)
  target_link_libraries(ddmr PRIVATE ddmr_alloc_counter)
  target_compile_definitions(ddmr PRIVATE DDMR_WITH_ALLOC_COUNTER)
endif()

# The front end: the `ddmr` executable (one verb per subcommand, docs/cli.md) and the project's
# scripts (setup, the test command, the demo). Each verb parses its options here and calls the
# layer that does the work (host/, study/, bench/, dds/, drivers/).

# The command line of every verb (tools/cli.hpp), on CLI11 (Debian libcli11-dev, header-only):
# its own library so that only one source file compiles CLI11, and the tests parse in-process.
# Links the CAN backend for the protocol names.
find_package(CLI11 2.1 REQUIRED CONFIG)
add_library(ddmr_cli STATIC src/cli.cpp)
target_include_directories(ddmr_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddmr_cli PUBLIC ddmr_host ddmr_study ddmr_bench ddmr_can_backend PRIVATE CLI11::CLI11)
target_compile_definitions(ddmr_cli PRIVATE DDMR_HAVE_DDS=$<BOOL:${DDMR_HAVE_DDS}>)  # bench jitter --dds-traffic

# `ddmr teleop / send-path / echo` (src/dds_tools.cpp; a stub that says the build has no DDS).
if(DDMR_HAVE_DDS)
  add_library(ddmr_dds_tools STATIC src/dds_tools.cpp)
  target_link_libraries(ddmr_dds_tools PUBLIC ddmr_dds ddmr_host)
else()
  add_library(ddmr_dds_tools STATIC src/dds_tools_stub.cpp)
  target_link_libraries(ddmr_dds_tools PUBLIC ddmr_dds_api ddmr_host)
endif()
target_include_directories(ddmr_dds_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

add_executable(ddmr src/main.cpp src/sim_node_main.cpp src/check_main.cpp src/keys_main.cpp)
target_link_libraries(ddmr PRIVATE ddmr_cli ddmr_host ddmr_study ddmr_bench ddmr_can_config ddmr_can_backend
                      ddmr_preflight_check ddmr_sim_can ddmr_dds_tools)
if(DDMR_COUNT_ALLOCATIONS)
  target_link_libraries(ddmr PRIVATE ddmr_alloc_counter)
  target_compile_definitions(ddmr PRIVATE DDMR_WITH_ALLOC_COUNTER)
endif()
if(DDMR_BENCH_MICRO_TARGET)
  add_dependencies(ddmr ${DDMR_BENCH_MICRO_TARGET})
endif()

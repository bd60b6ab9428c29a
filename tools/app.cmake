# The application library (config, runner, I/O) and the `ddmr` executable.

# `ddmr --version`: the project version and the git revision, regenerated at every build (the
# file is rewritten only when the revision changes). -DDDMR_GIT_REVISION=... gives it where there
# is no git checkout (a source tarball).
find_program(DDMR_GIT git)
set(DDMR_GIT_REVISION "" CACHE STRING "the revision `ddmr --version` prints (empty: git describe of the source tree)")
set(DDMR_VERSION_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/version.cpp)
set(_ddmr_version_cmd ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${DDMR_VERSION_CPP}
    -DVERSION=${PROJECT_VERSION} -DREVISION=${DDMR_GIT_REVISION} -DGIT=${DDMR_GIT}
    -P ${PROJECT_SOURCE_DIR}/cmake/git_revision.cmake)
execute_process(COMMAND ${_ddmr_version_cmd})
add_custom_target(ddmr_version COMMAND ${_ddmr_version_cmd} BYPRODUCTS ${DDMR_VERSION_CPP} VERBATIM)
add_library(ddmr_app STATIC
  ${CMAKE_CURRENT_LIST_DIR}/src/app_config.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/app_keys.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/io.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/runner.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/compare.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/realtime.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/live.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/board_header.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/paths.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/calibrate.cpp
  ${DDMR_VERSION_CPP}
)
add_dependencies(ddmr_app ddmr_version)
target_include_directories(ddmr_app PUBLIC ${CMAKE_CURRENT_LIST_DIR}/include)
# The shipped files relative to the executable (tools/paths.hpp, cmake/install.cmake): no path
# of this machine is compiled in.
target_compile_definitions(ddmr_app PRIVATE DDMR_BIN_TO_SHARE="${DDMR_BIN_TO_SHARE}")
target_link_libraries(ddmr_app PUBLIC ddmr_firmware ddmr_sim ddmr_yaml ddmr_linux_clock Threads::Threads ddmr_dds_api ddmr_dds_security)
target_compile_definitions(ddmr_app PRIVATE DDMR_HAVE_DDS=$<BOOL:${DDMR_HAVE_DDS}>)  # dds.enabled refused without it

# The command line of every verb (tools/cli.hpp), on CLI11 (Debian libcli11-dev, header-only):
# its own library so that only one source file compiles CLI11, and the tests parse in-process.
# Links the CAN backend for the protocol names.
find_package(CLI11 2.1 REQUIRED CONFIG)
add_library(ddmr_cli STATIC ${CMAKE_CURRENT_LIST_DIR}/src/cli.cpp)
target_link_libraries(ddmr_cli PUBLIC ddmr_app ddmr_can_backend PRIVATE CLI11::CLI11)
target_compile_definitions(ddmr_cli PRIVATE DDMR_HAVE_DDS=$<BOOL:${DDMR_HAVE_DDS}>)  # bench jitter --dds-traffic

option(DDMR_COUNT_ALLOCATIONS "Build the allocation counter into ddmr (the summary reports allocations per run)" ON)
add_executable(ddmr ${CMAKE_CURRENT_LIST_DIR}/src/main.cpp ${CMAKE_CURRENT_LIST_DIR}/src/backends.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/sim_node_main.cpp ${CMAKE_CURRENT_LIST_DIR}/src/bench_main.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/check_main.cpp ${CMAKE_CURRENT_LIST_DIR}/src/keys_main.cpp)
target_link_libraries(ddmr PRIVATE ddmr_cli ddmr_app ddmr_can_config ddmr_can_backend ddmr_sim_can ddmr_dds_tools)
if(DDMR_COUNT_ALLOCATIONS)
  target_link_libraries(ddmr PRIVATE ddmr_alloc_counter)
  target_compile_definitions(ddmr PRIVATE DDMR_WITH_ALLOC_COUNTER)
endif()

# The Linux executive (ddmr/host/): the configuration of a run, the runner that wires the firmware
# to its backend, the realtime setup of the cycle thread, the live producer (commands in, state
# out), telemetry I/O, UMBmark calibration and the board header. Start-up may allocate and throw;
# the cycle it runs does neither (docs/realtime.md). Tested in-process (tests/).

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

if(DDMR_HAVE_DDS)
  set(_dds_producer src/dds_producer.cpp)
else()
  set(_dds_producer src/dds_producer_stub.cpp)
endif()
add_library(ddmr_host STATIC
  src/app_config.cpp
  src/app_keys.cpp
  src/backends.cpp
  src/io.cpp
  src/runner.cpp
  src/realtime.cpp
  src/live.cpp
  src/board_header.cpp
  src/paths.cpp
  src/calibrate.cpp
  ${_dds_producer}
  ${DDMR_VERSION_CPP}
)
add_dependencies(ddmr_host ddmr_version)
target_include_directories(ddmr_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The shipped files relative to the executable (host/paths.hpp, cmake/install.cmake): no path
# of this machine is compiled in.
target_compile_definitions(ddmr_host PRIVATE DDMR_BIN_TO_SHARE="${DDMR_BIN_TO_SHARE}")
target_link_libraries(ddmr_host PUBLIC ddmr_firmware ddmr_sim ddmr_settings ddmr_linux_clock Threads::Threads ddmr_dds_api ddmr_dds_security
                      ddmr_can_config ddmr_can_backend)
if(DDMR_HAVE_DDS)
  target_link_libraries(ddmr_host PUBLIC ddmr_dds)
endif()
target_compile_definitions(ddmr_host PRIVATE DDMR_HAVE_DDS=$<BOOL:${DDMR_HAVE_DDS}>)  # dds.enabled refused without it

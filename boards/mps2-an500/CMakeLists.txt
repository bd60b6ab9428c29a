# boards/mps2-an500 — the unchanged core on QEMU's mps2-an500 (Cortex-M7, FPv5-D16), closed loop
# around the simulated robot compiled for the target. Its own CMake configuration:
#
#   cmake -S boards/mps2-an500 -B build-m7 -DDDMR_HOST_DDMR=build/tools/ddmr [-DDDMR_SCENARIO=config/paper.yaml]
#   cmake --build build-m7
#   qemu-system-arm -M mps2-an500 -nographic -semihosting -icount shift=0 -kernel build-m7/ddmr_m7.elf
#
# The scenario's values are baked in: the host's `ddmr config --emit-header` parses the YAML file
# (the parser stays on Linux) and writes ddmr_scenario.hpp, regenerated when the file changes.
# tools/ddmr-test builds it, runs it and compares its figures with the host's (tests/board/).
cmake_minimum_required(VERSION 3.25)
if(NOT CMAKE_TOOLCHAIN_FILE)
  set(CMAKE_TOOLCHAIN_FILE "${CMAKE_CURRENT_SOURCE_DIR}/../../cmake/arm-none-eabi.cmake")
endif()
project(ddmr_mps2_an500 LANGUAGES C CXX)

get_filename_component(DDMR_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
include(${DDMR_ROOT}/cmake/arm-core.cmake)  # hal + firmware as ddmr_firmware, the flags, Eigen

set(DDMR_HOST_DDMR "" CACHE FILEPATH "the host's ddmr executable (generates the scenario header)")
set(DDMR_SCENARIO "${DDMR_ROOT}/config/paper.yaml" CACHE FILEPATH "the scenario's YAML file")
if(NOT DDMR_HOST_DDMR)
  message(FATAL_ERROR "set DDMR_HOST_DDMR to the host's ddmr (build/tools/ddmr): it generates the scenario header")
endif()
set(scenario_header ${CMAKE_CURRENT_BINARY_DIR}/generated/ddmr_scenario.hpp)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_command(OUTPUT ${scenario_header}
  COMMAND ${DDMR_HOST_DDMR} config --emit-header ${scenario_header} --config ${DDMR_SCENARIO}
  DEPENDS ${DDMR_SCENARIO} ${DDMR_HOST_DDMR}
  COMMENT "ddmr config --emit-header: ${DDMR_SCENARIO} -> ddmr_scenario.hpp"
  VERBATIM)

# The portable part of the simulated robot (sim/CMakeLists.txt says which files).
add_library(ddmr_sim_core STATIC
  ${DDMR_ROOT}/sim/src/plant.cpp
  ${DDMR_ROOT}/sim/src/sim_robot.cpp
  ${DDMR_ROOT}/sim/src/sim_drives.cpp)
target_include_directories(ddmr_sim_core PUBLIC ${DDMR_ROOT}/sim/include)
target_link_libraries(ddmr_sim_core PUBLIC ddmr_firmware)

add_executable(ddmr_m7 main.cpp board.cpp startup.cpp sbrk.cpp refusal.cpp ${scenario_header})
target_include_directories(ddmr_m7 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(ddmr_m7 PRIVATE ddmr_sim_core ddmr_firmware m)
set_target_properties(ddmr_m7 PROPERTIES SUFFIX ".elf")
# Own start-up and memory map instead of newlib's crt0 (nostartfiles); newlib-nano for memcpy, libm.
target_link_options(ddmr_m7 PRIVATE -nostartfiles -T${CMAKE_CURRENT_SOURCE_DIR}/mps2-an500.ld
                    -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/ddmr_m7.map)
set_property(TARGET ddmr_m7 APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mps2-an500.ld)
# The symbol check of cross/ (no malloc, no exception support), but _sbrk is this board's own
# start-up heap guard (sbrk.cpp) and allowed.
add_custom_command(TARGET ddmr_m7 POST_BUILD
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DELF=$<TARGET_FILE:ddmr_m7> -DALLOW=_sbrk
          -P ${DDMR_ROOT}/cross/no_heap_check.cmake
  COMMAND ${CMAKE_SIZE} $<TARGET_FILE:ddmr_m7>
  VERBATIM)

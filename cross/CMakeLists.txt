# The portable core alone, cross-compiled for a microcontroller: hal/ and firmware/ as the static
# library ddmr_firmware (the same CMakeLists as the host build), plus ddmr_core_check, a
# bare-metal program that links the whole cycle, so every symbol the core needs resolves
# against newlib-nano, and after the link a check of its symbol table that nothing of the heap
# or of exceptions came in (malloc, free, _sbrk, __cxa_throw, __cxa_allocate_exception, operator
# new). tools/ddmr-test builds it and prints arm-none-eabi-size of both.
#
#   cmake -S cross -B build-arm        (the toolchain file cmake/arm-none-eabi.cmake by default)
#   cmake --build build-arm
cmake_minimum_required(VERSION 3.18...3.25)  # 3.18: find_path(... REQUIRED) below
if(NOT CMAKE_TOOLCHAIN_FILE)
  set(CMAKE_TOOLCHAIN_FILE "${CMAKE_CURRENT_SOURCE_DIR}/../cmake/arm-none-eabi.cmake")
endif()
project(ddmr_core LANGUAGES CXX)

if(NOT CMAKE_CROSSCOMPILING)
  message(FATAL_ERROR "cross/ builds the core for the target: configure with -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake")
endif()

get_filename_component(DDMR_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
include(${DDMR_ROOT}/cmake/arm-core.cmake)  # flags, Eigen, hal + firmware (shared with boards/)

add_executable(ddmr_core_check link_check.cpp)
target_link_libraries(ddmr_core_check PRIVATE ddmr_firmware m)
set_target_properties(ddmr_core_check PROPERTIES SUFFIX ".elf")
add_custom_command(TARGET ddmr_core_check POST_BUILD
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DELF=$<TARGET_FILE:ddmr_core_check> -P ${CMAKE_CURRENT_SOURCE_DIR}/no_heap_check.cmake
  VERBATIM)

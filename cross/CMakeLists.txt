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

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
add_compile_options(-Wall -Wextra -Wpedantic -Werror)
# -Wpsabi notes that GCC 7.1 changed how std::span of Eigen vectors is passed on ARM: the whole
# image is built by one compiler, so there is no old ABI to be compatible with.
add_compile_options(-Wno-psabi)

# Eigen is header-only: the host's headers serve the target (fixed-size types only in the core).
# EIGEN_NO_MALLOC makes any dynamic allocation inside Eigen an assertion (where asserts are on);
# the symbol check below proves it for the whole image in every build type.
find_path(DDMR_EIGEN_INCLUDE_DIR Eigen/Core PATHS /usr/include/eigen3 /usr/local/include/eigen3
          NO_CMAKE_FIND_ROOT_PATH REQUIRED)
add_library(Eigen3::Eigen INTERFACE IMPORTED)
set_target_properties(Eigen3::Eigen PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${DDMR_EIGEN_INCLUDE_DIR}"
                                               INTERFACE_COMPILE_DEFINITIONS "EIGEN_NO_MALLOC")

get_filename_component(DDMR_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
add_subdirectory(${DDMR_ROOT}/hal hal)
add_subdirectory(${DDMR_ROOT}/firmware firmware)

# The telemetry ring in RAM: 64 records (24 KB) instead of the Linux build's 32768 (12 MB).
target_compile_definitions(ddmr_firmware PUBLIC DDMR_TELEMETRY_RING_CAPACITY=64)

add_executable(ddmr_core_check link_check.cpp)
target_link_libraries(ddmr_core_check PRIVATE ddmr_firmware m)
set_target_properties(ddmr_core_check PROPERTIES SUFFIX ".elf")
add_custom_command(TARGET ddmr_core_check POST_BUILD
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DELF=$<TARGET_FILE:ddmr_core_check> -P ${CMAKE_CURRENT_SOURCE_DIR}/no_heap_check.cmake
  VERBATIM)

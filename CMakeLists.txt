cmake_minimum_required(VERSION 3.25)
project(ddmr_2tsm LANGUAGES CXX C VERSION 0.1.0)

# Firmware core of a differential-drive robot: kinematic + 2TSM cascade behind a HAL,
# simulated robot, CAN wheel-drive drivers. See README.md.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(DDMR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DDMR_WERROR "Treat warnings as errors" ON)
option(DDMR_BUILD_TESTS "Build the tests" ON)
option(DDMR_BUILD_BENCH "Build the benchmarks" ON)

add_compile_options(-Wall -Wextra -Wpedantic)
if(DDMR_WERROR)
  add_compile_options(-Werror)
  # GCC 12 at -O3 (Release) reports -Wrestrict inside libstdc++'s std::string operator+ (GCC bug
  # 105329) and -Wdangling-pointer / -Wmaybe-uninitialized on `{}` arguments that the callee
  # copies (tests' member initialisers): false positives fixed in GCC 13. They stay warnings there,
  # not errors; the CI build (RelWithDebInfo, -O2) does not emit them and keeps -Werror whole.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13 AND CMAKE_BUILD_TYPE STREQUAL "Release")
    add_compile_options(-Wno-error=restrict -Wno-error=dangling-pointer -Wno-error=maybe-uninitialized)
  endif()
endif()
option(DDMR_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; implies the sanitizers)" OFF)
if(DDMR_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(DDMR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)

# Test support that the executable can link too (allocation counter).
add_library(ddmr_alloc_counter STATIC tests/support/alloc_counter.cpp)
target_include_directories(ddmr_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tests/support)

add_subdirectory(hal)
add_subdirectory(firmware)
add_subdirectory(sim)
add_subdirectory(drivers)
add_subdirectory(sim/can)  # simulated CAN drives: needs the protocol libraries
add_subdirectory(tools)

if(DDMR_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(DDMR_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DDMR_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

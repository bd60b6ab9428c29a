# 3.18: nothing newer is used (find_path/find_program ... REQUIRED is the newest feature, in
# cross/); Ubuntu 22.04's 3.22 and Debian 12's 3.25 build it. "...3.25": the policies stay those of
# 3.25 where it runs (the behaviour this project was built with).
cmake_minimum_required(VERSION 3.18...3.25)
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
# Tests need GoogleTest (Debian libgtest-dev libgmock-dev), benchmarks Google Benchmark
# (libbenchmark-dev). AUTO (the default): built when found, else left out with a message, so a
# plain `cmake -S . -B build` on a robot computer builds `ddmr`; ON: required; OFF: left out.
set(DDMR_BUILD_TESTS AUTO CACHE STRING "Build the tests: ON (needs GoogleTest), OFF, AUTO (if GoogleTest is found)")
set(DDMR_BUILD_BENCH AUTO CACHE STRING "Build the benchmarks: ON (needs Google Benchmark), OFF, AUTO (if found)")
set_property(CACHE DDMR_BUILD_TESTS PROPERTY STRINGS ON OFF AUTO)
set_property(CACHE DDMR_BUILD_BENCH PROPERTY STRINGS ON OFF AUTO)
foreach(_what TESTS BENCH)
  if(_what STREQUAL "TESTS")
    set(_pkg GTest)
    set(_deb "libgtest-dev libgmock-dev")
  else()
    set(_pkg benchmark)
    set(_deb "libbenchmark-dev")
  endif()
  if(DDMR_BUILD_${_what} STREQUAL "AUTO")
    find_package(${_pkg} QUIET)
    if(${_pkg}_FOUND)
      set(DDMR_BUILD_${_what} ON)
    else()
      set(DDMR_BUILD_${_what} OFF)
      message(STATUS "ddmr: ${_pkg} not found (Debian ${_deb}): DDMR_BUILD_${_what} is OFF")
    endif()
  elseif(DDMR_BUILD_${_what})
    find_package(${_pkg} REQUIRED)
  endif()
endforeach()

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

# The installed layout (cmake/install.cmake): bin -> share/ddmr, relative, compiled into ddmr
# (host/paths.hpp); the build tree mirrors it (build/tools/ddmr -> build/share/ddmr, a copy of
# config/ and study/plot_compare.py, refreshed when they change).
include(GNUInstallDirs)
set(DDMR_INSTALL_SHAREDIR ${CMAKE_INSTALL_DATADIR}/ddmr)
set(DDMR_INSTALL_DOCDIR ${CMAKE_INSTALL_DATAROOTDIR}/doc/ddmr)
file(RELATIVE_PATH DDMR_BIN_TO_SHARE /p/${CMAKE_INSTALL_BINDIR} /p/${DDMR_INSTALL_SHAREDIR})
get_filename_component(_ddmr_stage ${CMAKE_BINARY_DIR}/tools/${DDMR_BIN_TO_SHARE} ABSOLUTE)
file(GLOB _ddmr_stage_configs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/config/*.yaml)
foreach(_f ${_ddmr_stage_configs})
  get_filename_component(_n ${_f} NAME)
  configure_file(${_f} ${_ddmr_stage}/config/${_n} COPYONLY)
endforeach()
configure_file(study/plot_compare.py ${_ddmr_stage}/plot_compare.py COPYONLY)

# Test support that the executable can link too (allocation counter).
add_library(ddmr_alloc_counter STATIC tests/support/alloc_counter.cpp)
target_include_directories(ddmr_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tests/support)

option(DDMR_COUNT_ALLOCATIONS "Build the allocation counter into ddmr (the summary reports allocations per run)" ON)

# The floors, lowest first (docs/architecture.md; tests/architecture checks that no include runs up).
add_subdirectory(hal)       # the interfaces the firmware talks to
add_subdirectory(can)       # the CAN frame and bus contract
add_subdirectory(settings)  # the YAML reader and key tables (start-up only)
add_subdirectory(firmware)  # the portable core: the cycle and its controllers
add_subdirectory(sim)       # the simulated robot
add_subdirectory(drivers)   # the Linux clock, SocketCAN, the drive protocols, the CAN backend
add_subdirectory(sim/can)   # simulated CAN drives: needs the protocol libraries
add_subdirectory(dds)       # the ROS 2 interface over Cyclone DDS
add_subdirectory(host)      # the Linux executive: configuration, runner, realtime, live producer
add_subdirectory(study)     # the controllers' study (`ddmr compare`)
add_subdirectory(bench)     # the timing benchmarks
add_subdirectory(tools)     # the `ddmr` executable's front end and the project's scripts

if(DDMR_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(DDMR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
include(cmake/install.cmake)

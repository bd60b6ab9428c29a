# The portable core for the target, shared by cross/ (library + link check) and boards/*/ (the
# images that run): C++20, warnings as errors, Eigen from the host's headers (header-only,
# EIGEN_NO_MALLOC), hal/ and firmware/ from their own CMakeLists as ddmr_hal and ddmr_firmware,
# the telemetry ring at 64 records. Included after project(); DDMR_ROOT is the repository.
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
# No fused multiply-add contraction: FPv5 has VFMA.F64, the host's x86-64 baseline has no FMA, so
# contracting a*b+c here would round differently from the host on every such expression
# (ISO C++ mode already defaults to off in GCC; said explicitly: the comparison with the host
# relies on it, docs/benchmarks.md).
add_compile_options(-ffp-contract=off)

# Eigen is header-only: the host's headers serve the target (fixed-size types only in the core).
# EIGEN_NO_MALLOC makes any dynamic allocation inside Eigen an assertion (where asserts are on);
# the symbol check (cross/no_heap_check.cmake) proves it for the whole image in every build type.
find_path(DDMR_EIGEN_INCLUDE_DIR Eigen/Core PATHS /usr/include/eigen3 /usr/local/include/eigen3
          NO_CMAKE_FIND_ROOT_PATH REQUIRED)
add_library(Eigen3::Eigen INTERFACE IMPORTED)
set_target_properties(Eigen3::Eigen PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${DDMR_EIGEN_INCLUDE_DIR}"
                                               INTERFACE_COMPILE_DEFINITIONS "EIGEN_NO_MALLOC")

add_subdirectory(${DDMR_ROOT}/hal hal)
add_subdirectory(${DDMR_ROOT}/firmware firmware)

# The telemetry ring in RAM: 64 records (24 KB) instead of the Linux build's 32768 (12 MB).
target_compile_definitions(ddmr_firmware PUBLIC DDMR_TELEMETRY_RING_CAPACITY=64)

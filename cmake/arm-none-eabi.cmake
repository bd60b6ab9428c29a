# Toolchain file: the portable core (hal/ + firmware/) for an ARM Cortex-M7 with a
# double-precision FPU, bare metal (arm-none-eabi-g++, newlib). Used by cross/CMakeLists.txt:
#   cmake -S cross -B build-arm -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake
# Debian packages: gcc-arm-none-eabi, libstdc++-arm-none-eabi-newlib, libnewlib-arm-none-eabi.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_AR arm-none-eabi-ar)
set(CMAKE_RANLIB arm-none-eabi-ranlib)
set(CMAKE_SIZE arm-none-eabi-size)
set(CMAKE_NM arm-none-eabi-nm)

# Cortex-M7, FPv5 double-precision FPU (the core computes in double), hard-float ABI, Thumb-2.
set(DDMR_ARM_CPU_FLAGS "-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb")
# Firmware rules: no exceptions, no RTTI; every function and object in its own section so the
# link keeps only what is used.
set(CMAKE_C_FLAGS_INIT "${DDMR_ARM_CPU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "${DDMR_ARM_CPU_FLAGS} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics")
# newlib-nano; the syscalls stubbed (nosys): the link check runs nowhere, it proves that the
# core's symbols resolve without an operating system. The board images (boards/*/) add their own
# start-up and linker script (-nostartfiles -T) and print through semihosting.
set(CMAKE_EXE_LINKER_FLAGS_INIT "--specs=nano.specs --specs=nosys.specs -Wl,--gc-sections")

# The compiler checks cannot link a hosted program: compile them as a static library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# Headers and libraries from the toolchain's sysroot only; programs from the host.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# Toolchain file for a Cortex-M4F (arm-none-eabi-gcc, hard float): the core and its C API as a
# static library for firmware.
#   cmake -S . -B build-m4f -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake
#   cmake --build build-m4f && cmake --install build-m4f --prefix /opt/azimuth-m4f
# installs lib/libazimuth_c.a and include/azimuth/azimuth.h (+ azimuth_params.h). A cross build
# builds only the firmware part (AZIMUTH_FIRMWARE_ONLY): no host libraries, tools or tests.
# AZIMUTH_ARM_CPU_FLAGS picks another core (default: Cortex-M4 with its single-precision FPU).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_AR arm-none-eabi-ar)
set(CMAKE_RANLIB arm-none-eabi-ranlib)
# Compiler checks link a static library, not an executable (no start-up code here).
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
set(AZIMUTH_ARM_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16"
    CACHE STRING "CPU flags of the target")
# As the embedded tier builds the core (embedded/build-cortex-m4f.sh): size-optimised, no
# exceptions or RTTI, nothing reads errno, one section per function for the linker to drop.
set(CMAKE_C_FLAGS_INIT "${AZIMUTH_ARM_CPU_FLAGS} -ffunction-sections -fdata-sections -fno-math-errno")
# AZIMUTH_NO_INTERVAL_TAP: the offline smoother's tap (a host-side feature) is left out.
set(CMAKE_CXX_FLAGS_INIT "${AZIMUTH_ARM_CPU_FLAGS} -ffunction-sections -fdata-sections -fno-math-errno -fno-exceptions -fno-rtti -Wno-psabi -DAZIMUTH_NO_INTERVAL_TAP")
# Release is -Os, not CMake's -O3 (the _INIT variables would only be prepended to it).
set(AZIMUTH_ARM_OPT "-Os" CACHE STRING "Optimisation of the firmware build: -Os (smallest) or -O2 (about 2.5x fewer instructions per update, about 1.5x the flash)")
set(CMAKE_C_FLAGS_RELEASE "${AZIMUTH_ARM_OPT} -DNDEBUG" CACHE STRING "C flags of a Release build")
set(CMAKE_CXX_FLAGS_RELEASE "${AZIMUTH_ARM_OPT} -DNDEBUG" CACHE STRING "C++ flags of a Release build")
set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

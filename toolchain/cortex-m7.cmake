# Bare-metal build of the freestanding core (calib, catalog reader) for a Cortex-M7 with the
# double-precision FPU (e.g. STM32H7), Debian gcc-arm-none-eabi + libstdc++-arm-none-eabi-newlib.
# Used with ZENITH_CORE_ONLY=ON through the cortex-m7 preset. Programs link with newlib-nano and
# no system calls (nosys); the link check in tests/build_checks/cortex_m7/ brings the start-up.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
# No operating system to run a test executable on: compiler checks build static libraries.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(zenith_m7_cpu_flags "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard")
# Eigen puts the temporaries of its dynamic-size kernels (products, triangular solves) on the
# stack with alloca on Linux, and on the heap where it knows no alloca (bare metal): give it the
# compiler's alloca, and no size above which it would fall back to the heap, so that no
# malloc is left in the image (the link check in tests/build_checks/cortex_m7/ proves it).
set(zenith_m7_eigen_flags "-DEIGEN_ALLOCA=__builtin_alloca -DEIGEN_STACK_ALLOCATION_LIMIT=0xFFFFFFFFu")
set(CMAKE_C_FLAGS_INIT "${zenith_m7_cpu_flags} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "${zenith_m7_cpu_flags} -ffunction-sections -fdata-sections \
-fno-exceptions -fno-rtti ${zenith_m7_eigen_flags}")
set(CMAKE_EXE_LINKER_FLAGS_INIT
    "${zenith_m7_cpu_flags} --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
# Eigen is header-only and architecture-independent: its CMake package is taken from the host.
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

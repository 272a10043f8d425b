cmake_minimum_required(VERSION 3.25)
project(zenith VERSION 0.1.0 DESCRIPTION "Zenith star sensor firmware" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Bare-metal builds (Cortex-M7) take only the freestanding core: calib and the catalog reader.
option(ZENITH_CORE_ONLY "Build only the freestanding core (calib, catalog reader)" OFF)
if(CMAKE_CROSSCOMPILING)
  set(zenith_host_default OFF)
else()
  set(zenith_host_default ON)
endif()
option(ZENITH_BUILD_TOOLS "Build the host tools (catalog builder, simulator, zenith CLI)" ${zenith_host_default})
option(ZENITH_BUILD_TESTS "Build the GoogleTest suites" ON)
option(ZENITH_BUILD_BENCHMARKS "Build the Google Benchmark suite" ${zenith_host_default})
if(ZENITH_CORE_ONLY)
  set(ZENITH_BUILD_TOOLS OFF)
  set(ZENITH_BUILD_TESTS OFF)
  set(ZENITH_BUILD_BENCHMARKS OFF)
endif()

include(GNUInstallDirs)

# Every target: strict warnings, the project root on the include path (`#include "calib/..."`),
# and Eigen's runtime allocation check, which tests switch on with
# Eigen::internal::set_is_malloc_allowed(false) (defined everywhere so Eigen's inline code is
# the same in every translation unit).
add_library(zenith_common INTERFACE)
target_compile_options(zenith_common INTERFACE
  -Wall -Wextra -Wshadow -Wdouble-promotion -Werror)
# GCC 12 reports -Wmaybe-uninitialized false positives inside Eigen's inlined evaluators at -O2/-O3
# (seen on the armhf build), -Wrestrict false positives inside libstdc++'s std::string at -O3
# (GCC bug 105329, seen on the aarch64 build), and on ARM notes an ABI change of GCC 7.1 for
# every span argument. None points at our code; all would break -Werror builds.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(zenith_common INTERFACE -Wno-maybe-uninitialized -Wno-restrict -Wno-psabi)
endif()
target_include_directories(zenith_common INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(zenith_common INTERFACE EIGEN_RUNTIME_NO_MALLOC)

# Core libraries (calib, catalog runtime, hal, firmware) are compiled without exceptions, RTTI
# or thread-safe static guards. The flags are private to them: host tools and tests that link
# the core may still use libraries that need exceptions (CLI11, nlohmann-json).
add_library(zenith_core_flags INTERFACE)
target_compile_options(zenith_core_flags INTERFACE
  -fno-exceptions -fno-rtti -fno-threadsafe-statics)

# zenith_core_library(TARGET): apply the core rules to a library target.
function(zenith_core_library target)
  target_link_libraries(${target} PRIVATE zenith_core_flags PUBLIC zenith_common)
endfunction()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

if(NOT ZENITH_CORE_ONLY)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(ERFA REQUIRED IMPORTED_TARGET erfa)
  pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
  # hal's frame files (FITS) need it on the target too, not only in the host tools.
  pkg_check_modules(CFITSIO REQUIRED IMPORTED_TARGET cfitsio)
endif()
if(ZENITH_BUILD_TOOLS)
  find_package(CLI11 REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
endif()
if(ZENITH_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
endif()
if(ZENITH_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(calib)
add_subdirectory(catalog)
if(NOT ZENITH_CORE_ONLY)
  add_subdirectory(hal)
  add_subdirectory(firmware)
endif()
if(ZENITH_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(ZENITH_BUILD_TESTS OR ZENITH_BUILD_BENCHMARKS)
  add_subdirectory(tests)
endif()

cmake_minimum_required(VERSION 3.20)
project(bracelet VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# A cross build (aarch64 Linux, arm-none-eabi) builds the firmware layers only, unless told otherwise.
if(CMAKE_CROSSCOMPILING)
  set(_host_default OFF)
else()
  set(_host_default ON)
endif()
option(BRACELET_BUILD_HOST_SIM "Build host-sim (needs libmatio)" ${_host_default})
option(BRACELET_BUILD_TESTS "Build the GoogleTest suites" ${_host_default})
option(BRACELET_BUILD_BENCH "Build the Google Benchmark programs" ${_host_default})
option(BRACELET_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BRACELET_WERROR "Treat warnings as errors" OFF)
option(BRACELET_BUILD_PYTHON "Build the Python module (needs pybind11 and host-sim)" ${_host_default})

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# Warnings: one interface target every project target links.
add_library(bracelet_warnings INTERFACE)
target_compile_options(bracelet_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                   -Wno-sign-conversion)
if(BRACELET_WERROR)
  target_compile_options(bracelet_warnings INTERFACE -Werror)
endif()

if(BRACELET_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_subdirectory(firmware)
add_subdirectory(hal)
add_subdirectory(drivers)
if(BRACELET_BUILD_HOST_SIM)
  add_subdirectory(host-sim)
endif()
if(BRACELET_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(BRACELET_BUILD_TESTS OR BRACELET_BUILD_BENCH)
  enable_testing()
  add_subdirectory(tests)
endif()
# Install rules, the CMake package and the Debian package (packaging/README.md).
add_subdirectory(packaging)

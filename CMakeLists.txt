cmake_minimum_required(VERSION 3.25)
project(evovox VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  # The solver is the product: an unoptimised build is never what a user wants by accident.
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

option(EVOVOX_BUILD_TESTS "Build the GoogleTest suite" ON)
option(EVOVOX_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(EVOVOX_BUILD_EXAMPLES "Build the examples" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Spectra REQUIRED)
find_package(Cholmod REQUIRED)

# Warnings for our own targets only.
add_library(evovox_warnings INTERFACE)
target_compile_options(evovox_warnings INTERFACE -Wall -Wextra -Wpedantic)

add_subdirectory(materials)
add_subdirectory(fem)
add_subdirectory(cli)

if(EVOVOX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EVOVOX_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(EVOVOX_BUILD_EXAMPLES)
  if(NOT EVOVOX_BUILD_TESTS)
    enable_testing()
  endif()
  add_subdirectory(examples)
endif()

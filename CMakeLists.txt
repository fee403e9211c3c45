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
# x86-64's baseline (SSE2) leaves the dense blocks of the factorization and the triangular
# solves two doubles wide and without fused multiply-add; AVX2 + FMA made the 40x10 modal
# solve 1.25x faster (docs/performance.md). Only when the build machine itself has them, since
# evovox is built where it runs; the whole project gets the flags so that Eigen's inline code
# agrees across translation units. AVX-512 (-march=native on Zen 4) measured slower.
option(EVOVOX_USE_AVX2 "Compile with AVX2 and FMA if the build machine supports them" ON)

if(EVOVOX_USE_AVX2 AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS "-mavx2 -mfma")
  check_cxx_source_runs("
    int main() {
      __builtin_cpu_init();
      return __builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") ? 0 : 1;
    }" EVOVOX_HOST_HAS_AVX2_FMA)
  unset(CMAKE_REQUIRED_FLAGS)
  if(EVOVOX_HOST_HAS_AVX2_FMA)
    add_compile_options(-mavx2 -mfma)
    # Keep Eigen's memory layout that of an SSE2 build (16-byte alignment, plain malloc): the
    # libraries we link that contain Eigen code (Ceres) were built that way, and objects that
    # cross between differently aligned builds are freed with the wrong allocator.
    add_compile_definitions(EIGEN_MAX_ALIGN_BYTES=16)
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
# Type and key errors name the JSON pointer of the value at fault (see materials/json_input.h).
# Changes basic_json's layout, so it is set once here for every target.
add_compile_definitions(JSON_DIAGNOSTICS=1)
find_package(CLI11 REQUIRED)
find_package(Spectra REQUIRED)
find_package(Cholmod REQUIRED)
find_package(Threads REQUIRED)
find_package(NLopt REQUIRED)
# Open MPI for runs and evaluations across ranks (docs/cluster.md): on when found.
option(EVOVOX_MPI "Build with MPI when it is found" ON)
set(EVOVOX_WITH_MPI OFF)
if(EVOVOX_MPI)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(EVOVOX_WITH_MPI ON)
  endif()
endif()
message(STATUS "evovox: MPI ${EVOVOX_WITH_MPI}")
include(EvovoxCeres)

# Warnings for our own targets only.
add_library(evovox_warnings INTERFACE)
target_compile_options(evovox_warnings INTERFACE -Wall -Wextra -Wpedantic)
# GCC 12 reports a false -Warray-bounds inside std::map for nlohmann::json built with
# JSON_DIAGNOSTICS; real out-of-bounds accesses are what scripts/sanitize.sh (ASan) checks.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(evovox_warnings INTERFACE -Wno-array-bounds)
endif()

# Layers, dependencies one way (docs/architecture.md): domain libraries, the core, engines over
# the core, tasks over the core and one domain library each, the command on top.
add_subdirectory(materials)
add_subdirectory(fem)
add_subdirectory(cppn)
add_subdirectory(geometry)
add_subdirectory(softbody)
add_subdirectory(core)
add_subdirectory(engines)
add_subdirectory(tasks)
add_subdirectory(cluster)
add_subdirectory(runs)
add_subdirectory(interactive)
add_subdirectory(serve)
add_subdirectory(cli)
include(Layers)
evovox_check_layers()
evovox_write_links("${PROJECT_BINARY_DIR}/architecture-links.txt")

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

cmake_minimum_required(VERSION 3.25)
project(topple VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(TOPPLE_BUILD_TESTS "Build the tests" ON)
option(TOPPLE_BUILD_BENCH "Build the Google Benchmark micro-benchmarks" ON)
option(TOPPLE_NATIVE "Compile for this machine's instruction set (-march=native)" ON)

find_package(OpenMP REQUIRED)
find_package(toml11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)
# Results must not depend on how the compiler contracts a*b+c: the same source gives the same bits
# at -O0 and -O3, with or without FMA hardware. (Thread-count independence does not need this,
# but reproducing a run on another build does.)
add_compile_options(-ffp-contract=off)
# Neither changes a result: sqrt sets no errno (we never read it) and FP operations are assumed not to
# trap (they do not: exceptions are masked). Both let the contact loop if-convert and vectorize.
add_compile_options(-fno-math-errno -fno-trapping-math)
if(TOPPLE_NATIVE AND CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-march=native)
endif()

# One library per top-level folder of src/topple, linked one way only (docs/ARCHITECTURE.md).
add_subdirectory(src/topple)

if(TOPPLE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TOPPLE_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()

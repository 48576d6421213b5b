cmake_minimum_required(VERSION 3.25)
# Line tables only: backtraces and profiles keep file and line, and the build is about a quarter
# quicker than with full debug information (-g; 6 sample files: median 0.75x the CPU time).
# Configure with CMAKE_BUILD_TYPE=Debug, or set this variable, for full debug information.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG" CACHE STRING "Flags of RelWithDebInfo builds")
project(gptpolicy VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(GPTPOLICY_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(GPTPOLICY_TESTS "Build the test suite" ON)
option(GPTPOLICY_BENCH "Build Google Benchmark targets" ON)

add_compile_options(-Wall -Wextra -Werror)
if(GPTPOLICY_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)

# Data files are read at run time from here unless GPTPOLICY_ASSETS / GPTPOLICY_CONFIGS say otherwise.
set(GPTPOLICY_ASSET_DIR "${CMAKE_SOURCE_DIR}/assets")
set(GPTPOLICY_CONFIG_DIR "${CMAKE_SOURCE_DIR}/configs")

add_subdirectory(src/gptpolicy)

if(GPTPOLICY_TESTS AND NOT GPTPOLICY_FUZZ)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(GPTPOLICY_BENCH AND NOT GPTPOLICY_FUZZ)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(GPTPOLICY_FUZZ)
  add_subdirectory(fuzz)
endif()

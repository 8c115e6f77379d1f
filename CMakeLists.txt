cmake_minimum_required(VERSION 3.22)
project(omnislam VERSION 0.1.0 LANGUAGES C CXX)

# ---------------------------------------------------------------------------
# Build settings. C++20, Ninja preferred, ccache when present.
# ---------------------------------------------------------------------------
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 11)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(OMNISLAM_BUILD_TESTS "Build the tests" ON)
option(OMNISLAM_BUILD_BENCH "Build the benchmarks" ON)
option(OMNISLAM_WERROR "Treat warnings as errors" OFF)
option(OMNISLAM_WITH_DDS "Build the DDS contract, transport, services and their tests" ON)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(OMNISLAM_WERROR)
  add_compile_options(-Werror)
endif()

# Sanitizers for every target, e.g. -DOMNISLAM_SANITIZE=address,undefined
# (tools/run-tests builds the CI subset so in build-asan; docs/robustness.md
# "Sanitizers"). Any error stops the process (no recovery).
set(OMNISLAM_SANITIZE "" CACHE STRING "Sanitizers, comma-separated (-fsanitize=...), e.g. address,undefined; empty: none")
if(OMNISLAM_SANITIZE)
  add_compile_options(-fsanitize=${OMNISLAM_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${OMNISLAM_SANITIZE})
endif()

# libFuzzer targets (tests/fuzz, tools/run-fuzz; docs/robustness.md "Fuzzing"):
# clang only, in a build folder of their own (build-fuzz). Every target is
# instrumented for coverage with ASan + UBSan; the fuzz executables add the
# libFuzzer driver (-fsanitize=fuzzer, tests/fuzz/CMakeLists.txt).
option(OMNISLAM_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang; use a separate build folder)" OFF)
if(OMNISLAM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "OMNISLAM_FUZZ=ON needs clang: -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ "
                        "(found ${CMAKE_CXX_COMPILER_ID}); tools/run-fuzz configures it")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

# Dependencies every room uses. Heavy ones (OpenCV, PCL, Ceres, DDS) are found
# by the rooms that need them, and their headers stay out of common headers.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

if(OMNISLAM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# The real-sensor test data folder when $OMNISLAM_TEST_DATA is not set at test
# time (read in place, never copied; README "Test data", tests/support/test_data.hpp).
set(OMNISLAM_TEST_DATA_DEFAULT "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data")

# Every omnislam-* executable is linked into this folder (cmake/OmnislamBinDir.cmake).
set(OMNISLAM_BIN_DIR "${CMAKE_BINARY_DIR}/bin")
include(OmnislamBinDir)

if(OMNISLAM_WITH_DDS)
  add_subdirectory(idl)
endif()
add_subdirectory(common)
add_subdirectory(fusion)
add_subdirectory(services)
add_subdirectory(tools)
if(OMNISLAM_BUILD_TESTS OR OMNISLAM_BUILD_BENCH)
  add_subdirectory(tests/support)
endif()
if(OMNISLAM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(OMNISLAM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(OMNISLAM_BUILD_BENCH)
  find_package(benchmark QUIET)
  add_subdirectory(bench)
endif()

omnislam_link_executables_into_bin_dir()

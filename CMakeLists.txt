cmake_minimum_required(VERSION 3.25)
project(densik VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DENSIK_WERROR "Treat compiler warnings as errors" OFF)
option(DENSIK_BUILD_TESTS "Build the test suite" ON)
option(DENSIK_BUILD_BENCHMARKS "Build densik-sim and the micro-benchmarks" ON)
option(DENSIK_BUILD_SERVER "Build the gRPC service (proto/, server/): densik-server and its tools" ON)
set(DENSIK_SANITIZE "" CACHE STRING "Sanitizers to build with: '', 'address,undefined' or 'thread'")
option(DENSIK_FUZZ "Build the libFuzzer targets of tests/fuzz (clang++ only; ASan + UBSan)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(DENSIK_WERROR)
  add_compile_options(-Werror)
endif()
if(DENSIK_SANITIZE)
  add_compile_options(-fsanitize=${DENSIK_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${DENSIK_SANITIZE})
endif()
if(DENSIK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DENSIK_FUZZ=ON needs clang++ (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  if(DENSIK_SANITIZE)
    message(FATAL_ERROR "DENSIK_FUZZ=ON brings its own sanitizers; leave DENSIK_SANITIZE empty")
  endif()
  if(NOT DENSIK_BUILD_SERVER)
    message(FATAL_ERROR "DENSIK_FUZZ=ON needs DENSIK_BUILD_SERVER=ON (the targets use server/)")
  endif()
  # Every densik source gets coverage instrumentation; only the fuzz targets link libFuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(viz)

if(DENSIK_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

if(DENSIK_BUILD_SERVER)
  add_subdirectory(proto)
  add_subdirectory(wire)
  add_subdirectory(server)
  add_subdirectory(client)
endif()

# Every test folder is registered from tests/CMakeLists.txt. Last: in a ThreadSanitizer build,
# tests/tsan annotates every executable defined before it. The fuzz targets build with
# DENSIK_FUZZ=ON even without the test suite.
if(DENSIK_BUILD_TESTS)
  enable_testing()
endif()
if(DENSIK_BUILD_TESTS OR DENSIK_FUZZ)
  add_subdirectory(tests)
endif()

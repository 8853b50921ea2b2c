cmake_minimum_required(VERSION 3.25)
project(ero VERSION 0.1.0 LANGUAGES CXX)

# Release unless the caller chose otherwise.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ERO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ERO_BUILD_BENCH "Build the benchmark programs" ON)

# Dependencies: all from Debian packages (scripts/setup.sh installs them).
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(Threads REQUIRED)

# Warnings for our own code, through one INTERFACE target.
add_library(ero_warnings INTERFACE)
target_compile_options(ero_warnings INTERFACE
  -Wall -Wextra -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wpedantic
  -Wdouble-promotion -Wimplicit-fallthrough
  # GCC 12 reports std::string appends as overlapping copies (GCC bug 105329).
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)

# scripts/fuzz.sh: libFuzzer targets (clang), with every library instrumented for coverage.
option(ERO_FUZZ "Build the fuzz targets with libFuzzer (clang only)" OFF)
if(ERO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ERO_FUZZ needs clang (CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(proto)
add_subdirectory(common)
add_subdirectory(worker)
add_subdirectory(server)
add_subdirectory(client)

if(ERO_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(ERO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

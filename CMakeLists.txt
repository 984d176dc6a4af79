# One build for all C++ of the SNG planner: libraries, executables, the pybind11 modules,
# C++ tests and LCM code generation. Configure through `make build` (scripts/setup.sh), which
# points CMake at the project's virtual environment (Python, pybind11, lcm, libtorch).
cmake_minimum_required(VERSION 3.22)
project(sng_planner LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SNG_BUILD_TESTS "Build C++ tests" ON)
option(SNG_BUILD_BENCHMARKS "Build Google Benchmark programs" ON)
option(SNG_WERROR "Treat warnings in project code as errors" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# Python extension modules and lcm-gen's Python output land here; python/sng/__init__.py
# adds this folder to the package path (see SNG_BUILD_DIR there).
set(SNG_PYTHON_OUT ${CMAKE_BINARY_DIR}/python/sng)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(lcm REQUIRED)
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.12 CONFIG REQUIRED)
find_package(Threads REQUIRED)
if(SNG_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()
if(SNG_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

include(cmake/SngHelpers.cmake)
include(cmake/LcmTypes.cmake)
sng_lcm_types(
  TARGET sng_lcmtypes
  JAR_NAME sng_lcmtypes
  SOURCES ${CMAKE_SOURCE_DIR}/lcm_types)

add_subdirectory(cpp)

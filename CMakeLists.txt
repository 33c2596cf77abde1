cmake_minimum_required(VERSION 3.25)
project(armada VERSION 0.1.0 DESCRIPTION "Co-simulation of networked adaptive manipulators over DDS"
        LANGUAGES C CXX)

option(ARMADA_WERROR "Treat compiler warnings as errors" OFF)
option(ARMADA_BUILD_TESTS "Build the test suite" ON)
option(ARMADA_BUILD_BENCHMARKS "Build the benchmarks (never part of the tests)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(Threads REQUIRED)
include(cmake/find_mujoco.cmake)  # libmujoco-dev: libs/mujoco, libs/plants and their tests

# Project-wide warning flags, linked PRIVATE by every target of ours.
add_library(armada_warnings INTERFACE)
target_compile_options(armada_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual)
if(ARMADA_WERROR)
  target_compile_options(armada_warnings INTERFACE -Werror)
endif()
# Boost 1.74 + C++20 + GCC 12: asio/awaitable.hpp breaks unless co_await support is off.
add_library(armada_asio INTERFACE)
target_link_libraries(armada_asio INTERFACE Boost::headers Threads::Threads)
target_compile_definitions(armada_asio INTERFACE BOOST_ASIO_DISABLE_CO_AWAIT BOOST_ASIO_NO_DEPRECATED)

add_subdirectory(idl)
add_subdirectory(libs)
add_subdirectory(services)
add_subdirectory(examples/laws)  # the example law plugin (the tests load it)

if(ARMADA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ARMADA_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

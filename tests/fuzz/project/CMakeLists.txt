# The libFuzzer targets, as a CMake project of its own: configured with clang-14 by
# tests/fuzz/run_fuzz.py (the main build uses g++), into <main build>/fuzz. It compiles the
# libraries under test from their sources with the fuzzer's instrumentation and
# AddressSanitizer + UndefinedBehaviorSanitizer; their dependencies (yaml-cpp, zstd, lz4,
# libddsc) are Debian's, uninstrumented.
cmake_minimum_required(VERSION 3.25)
project(armada_fuzz LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14 "
                      "(deploy/install-test-deps.sh installs clang-14, libfuzzer-14-dev and libclang-rt-14-dev)")
endif()
get_filename_component(ARMADA_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../../.. ABSOLUTE)
include(${ARMADA_ROOT}/cmake/find_mujoco.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(spdlog REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)

set(sanitize -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_compile_options(-g -O1 ${sanitize})
add_link_options(${sanitize})
# Libraries: coverage instrumentation without libFuzzer's main.
set(instrument -fsanitize=fuzzer-no-link)

file(GLOB core_sources CONFIGURE_DEPENDS ${ARMADA_ROOT}/libs/core/src/*.cpp)
file(GLOB scenario_sources CONFIGURE_DEPENDS ${ARMADA_ROOT}/libs/scenario/src/*.cpp)
# The parser checks `plant:` entries (user MJCF models) through libs/plants and libs/mujoco,
# and `law: plugin` entries through libs/laws (dlopen).
file(GLOB plant_sources CONFIGURE_DEPENDS ${ARMADA_ROOT}/libs/plants/src/*.cpp ${ARMADA_ROOT}/libs/mujoco/src/*.cpp
     ${ARMADA_ROOT}/libs/laws/src/*.cpp)
add_library(fuzz_scenario STATIC ${core_sources} ${scenario_sources} ${plant_sources})
target_include_directories(fuzz_scenario PUBLIC ${ARMADA_ROOT}/libs/core/include ${ARMADA_ROOT}/libs/scenario/include
                                                ${ARMADA_ROOT}/libs/plants/include ${ARMADA_ROOT}/libs/mujoco/include
                                                ${ARMADA_ROOT}/libs/laws/include ${ARMADA_ROOT}/include)
target_link_libraries(fuzz_scenario PUBLIC Eigen3::Eigen yaml-cpp mujoco::mujoco spdlog::spdlog ${CMAKE_DL_LIBS})
target_compile_options(fuzz_scenario PRIVATE ${instrument})

file(GLOB record_sources CONFIGURE_DEPENDS ${ARMADA_ROOT}/libs/record/src/*.cpp)
add_library(fuzz_record STATIC ${record_sources})
target_include_directories(fuzz_record PUBLIC ${ARMADA_ROOT}/libs/record/include)
target_link_libraries(fuzz_record PRIVATE PkgConfig::ZSTD PkgConfig::LZ4)
target_compile_options(fuzz_record PRIVATE ${instrument})

idlc_generate(TARGET fuzz_idl_gen FILES ${ARMADA_ROOT}/idl/armada.idl)
get_target_property(idl_sources fuzz_idl_gen INTERFACE_SOURCES)
get_target_property(idl_include fuzz_idl_gen INTERFACE_INCLUDE_DIRECTORIES)
# The XCDR1 variant too (as idl/CMakeLists.txt): the decoder reads XCDR1 with its ops.
include(${ARMADA_ROOT}/cmake/armada_xcdr1.cmake)
armada_xcdr1_generate(OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/xcdr1 IDL ${ARMADA_ROOT}/idl/armada.idl
                      CHECK_HEADER ${CMAKE_CURRENT_BINARY_DIR}/armada.h)
add_library(fuzz_cdr STATIC ${ARMADA_ROOT}/libs/dds/src/cdr.cpp ${idl_sources} ${ARMADA_XCDR1_SOURCES})
add_dependencies(fuzz_cdr fuzz_idl_gen)
set_source_files_properties(${idl_sources} ${ARMADA_XCDR1_SOURCES} PROPERTIES LANGUAGE C)
set_target_properties(fuzz_cdr PROPERTIES C_STANDARD 99)
target_include_directories(fuzz_cdr PUBLIC ${ARMADA_ROOT}/libs/dds/include ${idl_include} ${CMAKE_CURRENT_BINARY_DIR}/xcdr1)
target_link_libraries(fuzz_cdr PUBLIC CycloneDDS::ddsc)
target_compile_options(fuzz_cdr PRIVATE ${instrument})

foreach(t scenario mcap cdr)
  add_executable(${t}_fuzz ${CMAKE_CURRENT_SOURCE_DIR}/../${t}_fuzz.cpp)
  target_compile_options(${t}_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_options(${t}_fuzz PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(scenario_fuzz PRIVATE fuzz_scenario)
target_link_libraries(mcap_fuzz PRIVATE fuzz_record)
target_link_libraries(cdr_fuzz PRIVATE fuzz_cdr)

add_executable(armada_fuzz_corpus ${CMAKE_CURRENT_SOURCE_DIR}/../corpus_tool.cpp)
target_link_libraries(armada_fuzz_corpus PRIVATE fuzz_record)

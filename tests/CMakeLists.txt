find_package(GTest REQUIRED)
include(GoogleTest)
# Counts heap allocations on the calling thread (interposes malloc; an OBJECT library so the
# interposing definitions are always linked into the test executable). Its include folder,
# tests/support, also holds test_support.hpp (seeded random states) and the e2e harness.
add_library(armada_test_alloc OBJECT support/alloc_counter.cpp)
target_include_directories(armada_test_alloc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(armada_test_alloc PRIVATE armada_warnings)
# One folder per library (tests/<lib> tests libs/<lib>), each its own GoogleTest binary
# (label unit); then the end-to-end drivers of the real binaries.
add_subdirectory(core)
add_subdirectory(laws)
add_subdirectory(scenario)
add_subdirectory(mujoco)
add_subdirectory(dds)
add_subdirectory(services)
add_subdirectory(e2e)
add_subdirectory(external)
add_subdirectory(record)
add_subdirectory(report)
add_subdirectory(app)
add_subdirectory(js)
add_subdirectory(multihost)
add_subdirectory(cluster)
add_subdirectory(security)
add_subdirectory(fuzz)
add_subdirectory(live)
add_subdirectory(docs)

# Every executable under tests/ (gtest binaries, tools the e2e tests run), as one target for
# builds that need only the tests: the sanitizer job of .ci/run builds it in build-asan.
add_custom_target(armada_test_binaries)
get_property(_test_dirs DIRECTORY PROPERTY SUBDIRECTORIES)
foreach(_dir ${_test_dirs})
  get_property(_targets DIRECTORY ${_dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(_t ${_targets})
    get_target_property(_type ${_t} TYPE)
    if(_type STREQUAL "EXECUTABLE")
      add_dependencies(armada_test_binaries ${_t})
    endif()
  endforeach()
endforeach()

find_package(GTest REQUIRED)
include(GoogleTest)
# Counts heap allocations on the calling thread (interposes malloc; an OBJECT library so the
# interposing definitions are always linked into the test executable).
add_library(armada_test_alloc OBJECT support/alloc_counter.cpp)
target_include_directories(armada_test_alloc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(armada_test_alloc PRIVATE armada_warnings)
add_subdirectory(unit)
add_subdirectory(dds)
add_subdirectory(e2e)
add_subdirectory(record)
add_subdirectory(report)
add_subdirectory(js)

include(GoogleTest)

# The pre-#22 layout of ControllerDiagnostics (test_old_recordings.cpp), compiled as C once.
idlc_generate(TARGET armada_v0_idl_gen FILES v0_diagnostics.idl)
get_target_property(_v0_sources armada_v0_idl_gen INTERFACE_SOURCES)
get_target_property(_v0_include armada_v0_idl_gen INTERFACE_INCLUDE_DIRECTORIES)
add_library(armada_v0_idl STATIC ${_v0_sources})
add_dependencies(armada_v0_idl armada_v0_idl_gen)
set_target_properties(armada_v0_idl PROPERTIES LINKER_LANGUAGE C C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_include_directories(armada_v0_idl PUBLIC ${_v0_include})
target_link_libraries(armada_v0_idl PUBLIC CycloneDDS::ddsc)

add_executable(armada_dds_tests
  test_config.cpp
  test_entity.cpp
  test_error.cpp
  test_events.cpp
  isolation.cpp
  test_qos.cpp
  test_readwrite.cpp
  test_old_recordings.cpp
  test_sequence.cpp
  test_waitset.cpp)
target_link_libraries(armada_dds_tests PRIVATE armada_test_alloc armada_dds armada_idl armada_v0_idl armada_asio GTest::gtest_main armada_warnings)
# Every test gets its own process (gtest_discover_tests), DDS domain id and
# partition, so the suite runs in parallel and next to other suites.
gtest_discover_tests(armada_dds_tests
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS unit TIMEOUT 30)

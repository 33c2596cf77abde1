include(GoogleTest)

add_executable(armada_dds_tests
  test_config.cpp
  test_entity.cpp
  test_error.cpp
  test_events.cpp
  isolation.cpp
  test_qos.cpp
  test_readwrite.cpp
  test_sequence.cpp
  test_waitset.cpp)
target_link_libraries(armada_dds_tests PRIVATE armada_test_alloc armada_dds armada_idl armada_asio GTest::gtest_main armada_warnings)
# Every test gets its own process (gtest_discover_tests), DDS domain id and
# partition, so the suite runs in parallel and next to other suites.
gtest_discover_tests(armada_dds_tests
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS unit TIMEOUT 30)

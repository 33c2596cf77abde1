include(GoogleTest)

add_executable(armada_dds_tests
  config_test.cpp
  entity_test.cpp
  error_test.cpp
  events_test.cpp
  isolation.cpp
  qos_test.cpp
  readwrite_test.cpp
  sequence_test.cpp
  waitset_test.cpp)
target_link_libraries(armada_dds_tests PRIVATE armada_test_alloc armada_dds armada_idl armada_asio GTest::gtest_main armada_warnings)
# Every test gets its own process (gtest_discover_tests), DDS domain id and
# partition, so the suite runs in parallel and next to other suites.
gtest_discover_tests(armada_dds_tests
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS unit TIMEOUT 30)

add_executable(armada_unit_tests
  test_planar_arm.cpp
  test_graph.cpp
  test_fast_trig.cpp)
target_link_libraries(armada_unit_tests PRIVATE armada_core GTest::gtest_main armada_warnings)
gtest_discover_tests(armada_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

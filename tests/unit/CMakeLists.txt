add_executable(armada_unit_tests
  test_planar_arm.cpp
  test_graph.cpp
  test_fast_trig.cpp
  test_scenario.cpp
  test_simulator.cpp
  test_no_allocation.cpp
  test_faults.cpp
  test_observer.cpp
  test_mujoco.cpp)
target_link_libraries(armada_unit_tests PRIVATE armada_test_alloc armada_scenario armada_plants armada_mujoco mujoco::mujoco
  GTest::gtest_main armada_warnings)
target_compile_definitions(armada_unit_tests PRIVATE ARMADA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(armada_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# armada_core_tests: the model identities, graph math, fast trig, controller and simulator,
# the fault model, the leader observer, no allocation per step (libs/core; the scenarios
# they run are read with libs/scenario).
add_executable(armada_core_tests
  test_planar_arm.cpp
  test_graph.cpp
  test_fast_trig.cpp
  test_simulator.cpp
  test_no_allocation.cpp
  test_faults.cpp
  test_observer.cpp
  test_histogram.cpp
  test_service_kind.cpp
  test_law.cpp
  test_substep_check.cpp
  test_step_pool.cpp)
target_link_libraries(armada_core_tests PRIVATE armada_test_alloc armada_scenario armada_plants GTest::gtest_main armada_warnings)
target_compile_definitions(armada_core_tests PRIVATE ARMADA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(armada_core_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

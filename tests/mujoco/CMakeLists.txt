# armada_mujoco_tests: MuJoCo plants (libs/mujoco, docs/mujoco.md): M(q) and bias against
# the model, open loop against the builtin plant, determinism, divergence, no allocation.
add_executable(armada_mujoco_tests test_mujoco.cpp)
target_link_libraries(armada_mujoco_tests PRIVATE armada_test_alloc armada_scenario armada_plants armada_mujoco mujoco::mujoco
  GTest::gtest_main armada_warnings)
target_compile_definitions(armada_mujoco_tests PRIVATE ARMADA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(armada_mujoco_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

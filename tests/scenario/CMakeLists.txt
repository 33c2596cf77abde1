# armada_scenario_tests: the scenario parser (libs/scenario): the presets, every malformed
# file in tests/scenarios/bad, defaults, aliases, limits; the deployment keys (Hosts.*).
add_executable(armada_scenario_tests test_scenario.cpp test_hosts.cpp test_overrides.cpp)
target_link_libraries(armada_scenario_tests PRIVATE armada_scenario armada_plants GTest::gtest_main armada_warnings)
target_compile_definitions(armada_scenario_tests PRIVATE ARMADA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(armada_scenario_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The service runtime, catalog and run analysis (libs/services), without processes (the
# drivers on fake components and a fake clock: test_drivers.cpp, no DDS); the
# Cyclone configuration made from a scenario's hosts (Hosts.*, with tests/scenario).
add_executable(armada_services_tests test_catalog.cpp test_analysis.cpp test_runtime.cpp test_hosts.cpp
  test_drivers.cpp)
target_include_directories(armada_services_tests PRIVATE ${PROJECT_SOURCE_DIR}/libs/services/src)
target_link_libraries(armada_services_tests PRIVATE armada_services armada_plants nlohmann_json::nlohmann_json GTest::gtest_main armada_warnings)
target_compile_definitions(armada_services_tests PRIVATE ARMADA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(armada_services_tests PROPERTIES LABELS unit TIMEOUT 120 DISCOVERY_TIMEOUT 60)

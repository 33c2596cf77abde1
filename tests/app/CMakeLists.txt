# armada_app_tests: the study commands of libs/app: sweep and compare shards (their cells, the merge that
# gives the unsharded bytes, every refused merge).
add_executable(armada_app_tests test_sweep_shards.cpp)
target_link_libraries(armada_app_tests PRIVATE armada_app nlohmann_json::nlohmann_json GTest::gtest_main armada_warnings)
target_compile_definitions(armada_app_tests PRIVATE ARMADA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(armada_app_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

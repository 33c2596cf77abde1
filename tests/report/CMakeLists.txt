# Tests for armada_report, and a demo tool that writes a report of synthetic data (for the
# browser test; not installed).
add_executable(armada_report_tests test_report.cpp)
target_link_libraries(armada_report_tests PRIVATE armada_report GTest::gtest_main armada_warnings)
gtest_discover_tests(armada_report_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

add_executable(armada_report_demo report_demo.cpp)
target_link_libraries(armada_report_demo PRIVATE armada_report armada_warnings)

# armada_record_tests: MCAP writer/reader round trips, file layout checked by an independent
# byte-level parser, truncation and corruption handling, no allocation per message.
add_executable(armada_record_tests test_mcap.cpp)
target_link_libraries(armada_record_tests PRIVATE armada_record armada_test_alloc GTest::gtest_main armada_warnings)
gtest_discover_tests(armada_record_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

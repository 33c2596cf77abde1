# armada_live_tests: the live server against a Beast WebSocket client (label unit; every test
# binds port 0). armada_live_demo: a server publishing synthetic armada data (real XCDR2 bytes
# of the IDL types) for the JS and browser tests in tests/js.
add_executable(armada_live_tests test_server.cpp)
target_include_directories(armada_live_tests PRIVATE ${PROJECT_SOURCE_DIR}/libs/live/src)
target_link_libraries(armada_live_tests PRIVATE armada_live armada_asio armada_test_alloc GTest::gtest_main armada_warnings)
gtest_discover_tests(armada_live_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

add_executable(armada_live_demo demo.cpp)
target_link_libraries(armada_live_demo PRIVATE armada_live armada_dds armada_idl_text CLI11::CLI11 spdlog::spdlog armada_warnings)

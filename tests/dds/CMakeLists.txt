include(GoogleTest)

# The pre-#22 layout of ControllerDiagnostics (test_old_recordings.cpp), compiled as C once.
idlc_generate(TARGET armada_v0_idl_gen FILES v0_diagnostics.idl)
get_target_property(_v0_sources armada_v0_idl_gen INTERFACE_SOURCES)
get_target_property(_v0_include armada_v0_idl_gen INTERFACE_INCLUDE_DIRECTORIES)
add_library(armada_v0_idl STATIC ${_v0_sources})
add_dependencies(armada_v0_idl armada_v0_idl_gen)
set_target_properties(armada_v0_idl PROPERTIES LINKER_LANGUAGE C C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_include_directories(armada_v0_idl PUBLIC ${_v0_include})
target_link_libraries(armada_v0_idl PUBLIC CycloneDDS::ddsc)

add_executable(armada_dds_tests
  test_config.cpp
  test_entity.cpp
  test_error.cpp
  test_events.cpp
  isolation.cpp
  test_qos.cpp
  test_readwrite.cpp
  test_old_recordings.cpp
  test_sequence.cpp
  test_waitset.cpp)
target_link_libraries(armada_dds_tests PRIVATE armada_test_alloc armada_dds armada_idl armada_v0_idl armada_asio GTest::gtest_main armada_warnings)
# Every test gets its own process (gtest_discover_tests), DDS domain id and
# partition, so the suite runs in parallel and next to other suites.
gtest_discover_tests(armada_dds_tests
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS unit TIMEOUT 30)

# The XCDR1 representation (dds.representation: xcdr1, for Fast DDS peers): its own binary,
# labels unit and external (gtest_add_tests: gtest_discover_tests of CMake 3.25 cannot give
# a discovered test two labels), one process per test (a typed test's types in one).
add_executable(armada_xcdr1_tests test_xcdr1.cpp isolation.cpp)
target_link_libraries(armada_xcdr1_tests PRIVATE armada_dds armada_idl armada_asio GTest::gtest_main armada_warnings)
gtest_add_tests(TARGET armada_xcdr1_tests TEST_LIST _xcdr1_tests)
set_tests_properties(${_xcdr1_tests} PROPERTIES LABELS "unit;external" TIMEOUT 60)
# The build's check that the XCDR1 variant's C header is armada.h (cmake/armada_xcdr1_gen.cmake)
# exists and fires: run on another IDL (the pre-#22 ControllerDiagnostics), it must refuse.
add_test(NAME unit.idl.xcdr1_header_check
  COMMAND ${CMAKE_COMMAND} -DIDLC=${ARMADA_IDLC} -DIDL=${CMAKE_CURRENT_SOURCE_DIR}/v0_diagnostics.idl
          -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}/xcdr1_header_check -DCHECK_HEADER=${PROJECT_BINARY_DIR}/idl/armada.h
          -P ${PROJECT_SOURCE_DIR}/cmake/armada_xcdr1_gen.cmake)
set_tests_properties(unit.idl.xcdr1_header_check PROPERTIES LABELS "unit;external" TIMEOUT 60
  PASS_REGULAR_EXPRESSION "differs[ \n]+from[ \n]+[^ \n]*/idl/armada\\.h:")

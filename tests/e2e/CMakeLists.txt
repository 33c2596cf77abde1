find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME e2e.simulate_outputs
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/simulate_outputs.py $<TARGET_FILE:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/simulate_outputs)
set_tests_properties(e2e.simulate_outputs PROPERTIES LABELS e2e TIMEOUT 300)

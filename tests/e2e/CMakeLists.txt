find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME e2e.simulate_outputs
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/simulate_outputs.py $<TARGET_FILE:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/simulate_outputs)
set_tests_properties(e2e.simulate_outputs PROPERTIES LABELS e2e TIMEOUT 300)

add_executable(armada_inject armada_inject.cpp)
target_link_libraries(armada_inject PRIVATE armada_services CLI11::CLI11 armada_warnings)

foreach(case lockstep_equals_simulate topology_change two_runs late_follower killed_service bad_samples realtime)
  add_test(NAME e2e.dds.${case}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dds_run.py ${case} $<TARGET_FILE_DIR:armada>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/dds_${case})
  set_tests_properties(e2e.dds.${case} PROPERTIES LABELS e2e TIMEOUT 600)
endforeach()
add_test(NAME e2e.faults.lossy_lockstep
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dds_run.py faults $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/dds_faults)
set_tests_properties(e2e.faults.lossy_lockstep PROPERTIES LABELS "e2e;faults" TIMEOUT 600)
# Wall-clock pacing is judged against simulate: keep other heavy tests off the cores meanwhile.
set_tests_properties(e2e.dds.realtime PROPERTIES RUN_SERIAL TRUE)

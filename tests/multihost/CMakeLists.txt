# Multi-host runs on one machine: network namespaces + armada launch (needs root; skips otherwise).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
foreach(case lockstep loss secure)
  add_test(NAME multihost.netns.${case}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.py ${case} $<TARGET_FILE_DIR:armada>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/netns_${case} --duration 5 --loss 5 --deadline 540)
  # The namespaces use fixed addresses of their own, so two cases may run side by side;
  # the loss case reports a step time, so keep other heavy tests off the cores meanwhile.
  set_tests_properties(multihost.netns.${case} PROPERTIES LABELS "multihost;e2e" TIMEOUT 600 SKIP_RETURN_CODE 77
                       FIXTURES_REQUIRED multihost_netns)
endforeach()
set_tests_properties(multihost.netns.loss PROPERTIES RUN_SERIAL TRUE)
set_tests_properties(multihost.netns.secure PROPERTIES LABELS "multihost;security;e2e")
# Removes namespaces that a run killed by ctest's TIMEOUT left behind (their pid is gone).
add_test(NAME multihost.netns.cleanup
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.py cleanup $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/netns_cleanup)
set_tests_properties(multihost.netns.cleanup PROPERTIES LABELS multihost FIXTURES_CLEANUP multihost_netns)

# armada launch without root: two manifest hosts on 127.0.0.1, derived run id.
add_test(NAME multihost.launch_localhost
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/launch_localhost.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/launch_localhost --duration 3)
set_tests_properties(multihost.launch_localhost PROPERTIES LABELS "multihost;e2e" TIMEOUT 300)

# DDS Security: a secured run equals simulate; rogue participants never reach a plant.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_executable(armada_rogue armada_rogue.cpp)
target_link_libraries(armada_rogue PRIVATE armada_services CLI11::CLI11 armada_warnings)
add_test(NAME security.rogue_and_result
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/security_run.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work --duration 5)
set_tests_properties(security.rogue_and_result PROPERTIES LABELS "security;e2e" TIMEOUT 900 SKIP_RETURN_CODE 77)
# Secured presets whose services write more than the basic topics, with grants from their catalog.
foreach(spec "observer|deploy/scenarios/paper-example-4.1-observer.yaml" "lossy|deploy/scenarios/paper-example-4.1-lossy.yaml")
  string(REPLACE "|" ";" spec "${spec}")
  list(GET spec 0 name)
  list(GET spec 1 file)
  add_test(NAME security.${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/secured_preset.py $<TARGET_FILE_DIR:armada>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/${name} ${file})
  set_tests_properties(security.${name} PROPERTIES LABELS "security;e2e" TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()

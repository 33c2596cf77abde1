find_package(Python3 REQUIRED COMPONENTS Interpreter)
# Independent implementations of armada services, written from docs/protocol.md alone:
# an external plant (plant/) and an external follower (follower/). They link only Cyclone
# DDS's C API, idlc's output of idl/armada.idl (armada_idl), nlohmann json for their setup
# file, and libs/core for the math of their own model; nothing else of armada
# (external.includes checks their sources, the check below their link libraries).
set(_external_allowed armada_core armada_idl nlohmann_json::nlohmann_json CycloneDDS::ddsc)
foreach(svc plant follower)
  add_executable(armada_external_${svc} ${svc}/external_${svc}.cpp)
  target_link_libraries(armada_external_${svc} PRIVATE ${_external_allowed})
  set_target_properties(armada_external_${svc} PROPERTIES OUTPUT_NAME external-${svc})
  get_target_property(_libs armada_external_${svc} LINK_LIBRARIES)
  foreach(lib ${_libs})
    if(NOT lib IN_LIST _external_allowed)
      message(FATAL_ERROR "tests/external: armada_external_${svc} links ${lib}; an external service links only ${_external_allowed}")
    endif()
  endforeach()
endforeach()

add_test(NAME external.includes
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_includes.py ${PROJECT_SOURCE_DIR})
set_tests_properties(external.includes PROPERTIES LABELS "unit;external" TIMEOUT 60)
add_test(NAME external.includes.self_test
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_includes.py ${PROJECT_SOURCE_DIR} --self-test)
set_tests_properties(external.includes.self_test PROPERTIES LABELS "unit;external" TIMEOUT 60)

# Byte identity with an external plant / follower in place of armada's own, both layouts
# for the rest; a SIGKILL and --restart of the external one mid-run; the refusals.
foreach(svc plant follower)
  if(svc STREQUAL "plant")
    set(_name plant-2)
  else()
    set(_name follower-3)
  endif()
  foreach(layout single per-service)
    set(_test external.${svc})
    if(layout STREQUAL "per-service")
      set(_test external.${svc}.per_service)
    endif()
    add_test(NAME ${_test}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/external_service.py $<TARGET_FILE_DIR:armada> ${PROJECT_SOURCE_DIR}
              ${CMAKE_CURRENT_BINARY_DIR}/${_test} --service ${_name} --exe $<TARGET_FILE:armada_external_${svc}>
              --processes ${layout})
    set_tests_properties(${_test} PROPERTIES LABELS "e2e;external" TIMEOUT 600)
  endforeach()
  add_test(NAME external.${svc}.restart
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/external_service.py $<TARGET_FILE_DIR:armada> ${PROJECT_SOURCE_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/external.${svc}.restart --service ${_name} --exe $<TARGET_FILE:armada_external_${svc}>
            --crash)
  set_tests_properties(external.${svc}.restart PROPERTIES LABELS "e2e;external;faults" TIMEOUT 600)
endforeach()
add_test(NAME external.refusals
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/refusals.py $<TARGET_FILE_DIR:armada> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/external.refusals --exe $<TARGET_FILE:armada_external_plant>)
set_tests_properties(external.refusals PROPERTIES LABELS "e2e;external" TIMEOUT 600)
add_subdirectory(fastdds)

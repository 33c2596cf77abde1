# Fast DDS 2.9 (Debian 12: libfastrtps-dev, fastddsgen; deploy/install-test-deps.sh) against
# armada's services with dds.representation: xcdr1 (docs/protocol.md "Other DDS
# implementations"). Types from fastddsgen on idl/armada.idl as it is, at build time. Without
# Fast DDS the tests are still registered and skip (exit 77) saying what is missing.
#   external.fastdds.realtime_reader  a Fast DDS reader of a realtime run: what it got equals run.mcap
#   external.fastdds.lockstep_leader  a Fast DDS leader of a lockstep run (--external leader):
#                                     trajectory.csv byte-identical to armada simulate
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_program(FASTDDSGEN fastddsgen)
find_package(fastcdr QUIET)
find_package(fastrtps QUIET)
set(_missing "")
if(NOT FASTDDSGEN)
  list(APPEND _missing "fastddsgen (package fastddsgen)")
endif()
if(NOT fastcdr_FOUND OR NOT fastrtps_FOUND)
  list(APPEND _missing "the Fast DDS libraries (package libfastrtps-dev)")
endif()

set(_driver_args $<TARGET_FILE_DIR:armada> ${PROJECT_SOURCE_DIR})
if(_missing)
  list(JOIN _missing " and " _why)
  message(STATUS "Fast DDS tests (label external) will skip: no ${_why}")
  set(_fastdds_bin "missing:no ${_why}")
else()
  # fastddsgen 2.3.0 with its defaults: no -typeobject (Cyclone 0.10 drops an endpoint that
  # announces Fast DDS's TYPE_INFORMATION). One fix-up: a string bounded by a module constant
  # (string<MAX_EVENT_TEXT>) comes out as fixed_string<MAX_EVENT_TEXT> also outside the
  # namespace in armada.cxx, where the constant needs armada:: (else it does not compile).
  # The wire is unchanged.
  set(_gen ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen)
  set(_idl ${PROJECT_SOURCE_DIR}/idl/armada.idl)
  set(_types ${_gen}/armada.cxx ${_gen}/armada.h ${_gen}/armadaPubSubTypes.cxx ${_gen}/armadaPubSubTypes.h)
  add_custom_command(
    OUTPUT ${_types}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen}
    COMMAND ${FASTDDSGEN} -replace -d ${_gen} ${_idl}
    COMMAND sed -i -e "s/fixed_string<\\([A-Za-z_][A-Za-z0-9_]*\\)>/fixed_string<armada::\\1>/g" ${_gen}/armada.cxx
    DEPENDS ${_idl}
    COMMENT "fastddsgen ${_idl}"
    VERBATIM)
  add_library(armada_fastdds_types STATIC ${_types})
  target_include_directories(armada_fastdds_types SYSTEM PUBLIC ${_gen})
  target_link_libraries(armada_fastdds_types PUBLIC fastrtps fastcdr)
  set_target_properties(armada_fastdds_types PROPERTIES CXX_STANDARD 17)

  add_executable(armada_fastdds_reader armada_fastdds_reader.cpp)
  target_link_libraries(armada_fastdds_reader PRIVATE armada_fastdds_types armada_warnings)
  # The leader computes its trajectory with libs/core from the scenario (libs/scenario).
  add_executable(armada_fastdds_leader armada_fastdds_leader.cpp)
  target_link_libraries(armada_fastdds_leader PRIVATE armada_fastdds_types armada_scenario armada_core armada_warnings)
  foreach(t armada_fastdds_reader armada_fastdds_leader)
    target_compile_definitions(${t} PRIVATE FASTDDS_TEST_PROFILE="${CMAKE_CURRENT_SOURCE_DIR}/fastdds_loopback.xml")
  endforeach()
  set(_fastdds_bin $<TARGET_FILE_DIR:armada_fastdds_reader>)
endif()

foreach(case realtime_reader lockstep_leader)
  add_test(NAME external.fastdds.${case}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/${case}.py ${_driver_args} ${CMAKE_CURRENT_BINARY_DIR}/${case}
            --fastdds "${_fastdds_bin}")
  set_tests_properties(external.fastdds.${case} PROPERTIES LABELS external TIMEOUT 300 SKIP_RETURN_CODE 77)
endforeach()
# Realtime pacing: keep other heavy tests off the cores meanwhile.
set_tests_properties(external.fastdds.realtime_reader PROPERTIES RUN_SERIAL TRUE)

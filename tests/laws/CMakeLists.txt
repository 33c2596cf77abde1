# Law plugins: the example's law and the loader's refusals, one wrong plugin each (bad_law.c).
set(_bad_laws no_entry abi null_fn refuse compute_fails nan)
foreach(kind ${_bad_laws})
  string(TOUPPER ${kind} _up)
  add_library(armada_bad_law_${kind} MODULE bad_law.c)
  target_compile_definitions(armada_bad_law_${kind} PRIVATE BAD_${_up})
  target_include_directories(armada_bad_law_${kind} PRIVATE ${PROJECT_SOURCE_DIR}/include)
  set_target_properties(armada_bad_law_${kind} PROPERTIES OUTPUT_NAME bad_law_${kind} PREFIX "lib" C_VISIBILITY_PRESET hidden
                        LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
  target_link_libraries(armada_bad_law_${kind} PRIVATE m)
  list(APPEND _bad_defs "ARMADA_BAD_LAW_${_up}=\"$<TARGET_FILE:armada_bad_law_${kind}>\"")
endforeach()

add_executable(armada_laws_tests test_plugin_law.cpp)
target_link_libraries(armada_laws_tests PRIVATE armada_test_alloc armada_laws armada_scenario armada_plants GTest::gtest_main armada_warnings)
target_compile_definitions(armada_laws_tests PRIVATE ARMADA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           ARMADA_EXAMPLE_LAW="$<TARGET_FILE:armada_example_law>" ${_bad_defs})
add_dependencies(armada_laws_tests armada_example_law)
foreach(kind ${_bad_laws})
  add_dependencies(armada_laws_tests armada_bad_law_${kind})
endforeach()
gtest_discover_tests(armada_laws_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

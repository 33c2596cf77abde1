# Fuzzing, bounded (label `fuzz`): libFuzzer targets for the scenario parser, the MCAP reader
# and the CDR decoder, built with clang-14 as a project of their own (tests/fuzz/project)
# into ${CMAKE_BINARY_DIR}/fuzz by fuzz.build, then each run for ARMADA_FUZZ_SECONDS after
# replaying its regression files (run_fuzz.py says how).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(ARMADA_FUZZ_SECONDS 60 CACHE STRING "Seconds each libFuzzer target fuzzes in ctest (label fuzz)")
set(ARMADA_FUZZ_CC clang-14 CACHE STRING "C compiler of the fuzz targets")
set(ARMADA_FUZZ_CXX clang++-14 CACHE STRING "C++ compiler of the fuzz targets")
set(fuzz_dir ${CMAKE_BINARY_DIR}/fuzz)
add_test(NAME fuzz.build
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.py build ${PROJECT_SOURCE_DIR} ${fuzz_dir}
          ${ARMADA_FUZZ_CC} ${ARMADA_FUZZ_CXX})
set_tests_properties(fuzz.build PROPERTIES LABELS fuzz FIXTURES_SETUP fuzz_targets TIMEOUT 1800)
math(EXPR fuzz_timeout "${ARMADA_FUZZ_SECONDS} + 300")
foreach(target scenario mcap cdr)
  add_test(NAME fuzz.${target}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.py run ${target} ${PROJECT_SOURCE_DIR} ${fuzz_dir}
            ${ARMADA_FUZZ_SECONDS})
  set_tests_properties(fuzz.${target} PROPERTIES LABELS fuzz FIXTURES_REQUIRED fuzz_targets TIMEOUT ${fuzz_timeout})
endforeach()

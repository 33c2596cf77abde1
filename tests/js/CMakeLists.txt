# Independent-reader tests: armada's run.mcap and report.html checked with the official MCAP and
# OMG IDL readers from npm and with Debian's headless Chromium (drivers in record/, one per
# case; what they share: record/record_common.py and tests/support/harness.py). npm packages
# are test-only: js.npm_ci installs them from the committed package-lock.json into
# ${CMAKE_BINARY_DIR}/js (never into the source tree). Tools: deploy/install-test-deps.sh.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# The build-tree copy the node scripts run from (node_modules lands next to them). configure_file
# makes CMake re-run, and re-copy, whenever one of these changes.
set(ARMADA_JS_DIR ${CMAKE_BINARY_DIR}/js)
foreach(f package.json package-lock.json check_mcap.mjs check_report.mjs make_fixture.mjs check_live.mjs check_live_page.mjs
          check_live_run.mjs)
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/${f} ${ARMADA_JS_DIR}/${f} COPYONLY)
endforeach()

set(driver_args ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${PROJECT_SOURCE_DIR})

add_test(NAME js.npm_ci
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/record/npm_ci.py ${driver_args} ${CMAKE_CURRENT_BINARY_DIR}/npm_ci ${ARMADA_JS_DIR})
set_tests_properties(js.npm_ci PROPERTIES FIXTURES_SETUP js_deps LABELS "e2e;browser" TIMEOUT 300)

# Checkers against fixtures they make themselves (no armada binary involved).
add_test(NAME js.self_test
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/record/self_test.py ${driver_args} ${CMAKE_CURRENT_BINARY_DIR}/self_test ${ARMADA_JS_DIR})
set_tests_properties(js.self_test PROPERTIES FIXTURES_REQUIRED js_deps LABELS e2e TIMEOUT 300)

# With the product: each runs `armada run` (a dozen processes; CPU-heavy on small machines).
foreach(spec "e2e.record.readers|readers|e2e" "e2e.record.killed_logger|killed_logger|e2e;faults" "browser.report|report|browser"
             "browser.sweep|sweep|browser;faults")
  string(REPLACE "|" ";" spec "${spec}")
  list(GET spec 0 name)
  list(GET spec 1 case)
  list(SUBLIST spec 2 -1 labels)
  add_test(NAME ${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/record/${case}.py ${driver_args} ${CMAKE_CURRENT_BINARY_DIR}/${case} ${ARMADA_JS_DIR})
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED js_deps LABELS "${labels}" TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()

# The same readers on a run with dds.representation: xcdr1 (the XCDR1 variant of the types, for
# Fast DDS peers; tests/external): every message plain XCDR1, decoded with the recording's schema.
add_test(NAME external.record.readers_xcdr1
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/record/readers.py ${driver_args} ${CMAKE_CURRENT_BINARY_DIR}/readers_xcdr1
          ${ARMADA_JS_DIR} --xcdr1)
set_tests_properties(external.record.readers_xcdr1 PROPERTIES FIXTURES_REQUIRED js_deps LABELS external TIMEOUT 300 RUN_SERIAL TRUE)

# The live server (libs/live) with Foxglove's own client and on the page, against
# armada_live_demo (tests/live; no DDS, port 0): drivers in live/ (live/live_common.py).
# With the product (`armada run --live`): e2e.live.run, e2e.live.stuck, browser.live.run_page.
foreach(spec "e2e.live.foxglove|foxglove|e2e" "e2e.live.self_test|self_test|e2e" "browser.live.page|page|browser" "e2e.live.run|run|e2e"
             "e2e.live.stuck|stuck|e2e;faults" "browser.live.run_page|run_page|browser")
  string(REPLACE "|" ";" spec "${spec}")
  list(GET spec 0 name)
  list(GET spec 1 case)
  list(SUBLIST spec 2 -1 labels)
  add_test(NAME ${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/live/${case}.py ${driver_args}
            ${CMAKE_CURRENT_BINARY_DIR}/live_${case} ${ARMADA_JS_DIR})
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED js_deps LABELS "${labels}" TIMEOUT 300)
endforeach()
# The Foxglove layout names only topics and members the live server really has.
add_test(NAME e2e.live.layout
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/live/layout.py ${driver_args}
          ${CMAKE_CURRENT_BINARY_DIR}/live_layout ${ARMADA_JS_DIR})
set_tests_properties(e2e.live.layout PROPERTIES LABELS e2e TIMEOUT 120)

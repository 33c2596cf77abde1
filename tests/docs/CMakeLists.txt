# The documentation: every relative link in README.md and docs/ resolves, no file refers
# outside the repository, and the catalog table in docs/architecture.md is the catalog's.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME unit.docs.links
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_links.py ${PROJECT_SOURCE_DIR})
set_tests_properties(unit.docs.links PROPERTIES LABELS unit TIMEOUT 60)
add_test(NAME unit.docs.catalog
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_links.py ${PROJECT_SOURCE_DIR} --catalog $<TARGET_FILE:armada>)
set_tests_properties(unit.docs.catalog PROPERTIES LABELS unit TIMEOUT 60)
# The code's shape (docs/architecture.md "Adding things"): no file in libs/ or services/ over 600
# lines, no function over 120, the repository maps list every library, no service name written
# as a literal outside the service-kind table; its function finder and name check
# is checked on built-in samples first.
add_test(NAME unit.code.shape.self_test
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_code_shape.py ${PROJECT_SOURCE_DIR} --self-test)
set_tests_properties(unit.code.shape.self_test PROPERTIES LABELS unit TIMEOUT 60)
add_test(NAME unit.code.shape
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_code_shape.py ${PROJECT_SOURCE_DIR})
set_tests_properties(unit.code.shape PROPERTIES LABELS unit TIMEOUT 60)

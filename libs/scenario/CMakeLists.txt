# armada_scenario: YAML scenario files -> plain, validated structs.
add_library(armada_scenario STATIC
  src/scenario.cpp
  src/yaml_field.cpp
  src/graph_section.cpp
  src/follower_section.cpp
  src/faults_section.cpp
  src/hosts.cpp)
target_include_directories(armada_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armada_scenario PUBLIC armada_core PRIVATE armada_plants yaml-cpp armada_warnings)

# armada_scenario: YAML scenario files -> plain, validated structs.
add_library(armada_scenario STATIC
  src/scenario.cpp
  src/yaml_field.cpp
  src/graph_section.cpp
  src/follower_section.cpp
  src/faults_section.cpp
  src/hosts.cpp)
target_include_directories(armada_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armada_scenario PUBLIC armada_core PRIVATE yaml-cpp armada_warnings)
# The parser is given the plant engines' rules (armada/plant_registry.hpp): it must not link
# a physics engine, so that `validate` and every reader of scenarios stays free of one.
get_target_property(_armada_scenario_links armada_scenario LINK_LIBRARIES)
foreach(_lib armada_plants armada_mujoco mujoco::mujoco)
  if(_lib IN_LIST _armada_scenario_links)
    message(FATAL_ERROR "armada_scenario links ${_lib}: give the parser a plant_registry instead")
  endif()
endforeach()

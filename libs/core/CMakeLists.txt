# armada_core: the paper's mathematics and the in-process simulator. Eigen only: no DDS,
# no Asio, no I/O (threads only for stepping one exchange step in parallel: step_pool).
add_library(armada_core STATIC
  src/planar_arm.cpp
  src/graph.cpp
  src/faults.cpp
  src/leader.cpp
  src/subtask.cpp
  src/controller.cpp
  src/law.cpp
  src/observer.cpp
  src/plant.cpp
  src/nodes.cpp
  src/substep_check.cpp
  src/step_pool.cpp
  src/simulator.cpp
  src/statistics.cpp
  src/service_kind.cpp
  src/plant_registry.cpp)
target_include_directories(armada_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armada_core PUBLIC Eigen3::Eigen Threads::Threads PRIVATE armada_warnings)
set_target_properties(armada_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# armada_services: the five services of a run as components, the runtime that hosts and
# steps them (runtime/), the service catalog, and the orchestrator (orchestrator/: armada run and
# launch, the run watch, which services run where, the Cyclone configuration), over armada_dds.
add_library(armada_services STATIC
  src/context.cpp src/wire.cpp src/catalog.cpp src/ports.cpp src/components.cpp src/recording.cpp
  src/runtime/inputs.cpp src/runtime/driver.cpp src/runtime/lockstep.cpp src/runtime/realtime.cpp
  src/runtime/host.cpp src/runtime/host_main.cpp
  src/leader/leader.cpp src/topology/topology.cpp src/plant/plant.cpp src/follower/follower.cpp
  src/logger/logger.cpp src/logger/parts.cpp src/logger/summary.cpp src/logger/analysis.cpp src/logger/live_feed.cpp
  src/orchestrator/orchestrator.cpp src/orchestrator/run_watch.cpp src/orchestrator/service_sets.cpp
  src/orchestrator/cyclone_config.cpp src/orchestrator/launch.cpp
  src/orchestrator/external_setup.cpp)
target_include_directories(armada_services PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(armada_services PUBLIC armada_dds armada_output armada_record armada_idl_text armada_asio spdlog::spdlog
  PRIVATE armada_plants armada_live CLI11::CLI11 nlohmann_json::nlohmann_json armada_warnings)

# armada_services: the five services of a run and the orchestrator, over armada_dds.
add_library(armada_services STATIC src/context.cpp src/wire.cpp src/services.cpp src/orchestrator.cpp src/recording.cpp src/cyclone_config.cpp src/launch.cpp)
target_include_directories(armada_services PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armada_services PUBLIC armada_dds armada_output armada_record armada_idl_text armada_asio spdlog::spdlog PRIVATE nlohmann_json::nlohmann_json armada_warnings)

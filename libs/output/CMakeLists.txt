# armada_output: trajectory.csv and summary.json, shared by every way of running.
add_library(armada_output STATIC src/recorder.cpp src/out_dir.cpp)
target_include_directories(armada_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armada_output PUBLIC armada_scenario PRIVATE nlohmann_json::nlohmann_json armada_warnings)

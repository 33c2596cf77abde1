# armada_app: the commands of the `armada` tool.
add_library(armada_app STATIC src/commands.cpp src/sweep.cpp src/sweep_merge.cpp src/shards.cpp src/compare.cpp src/mjcf.cpp)
target_compile_definitions(armada_app PRIVATE ARMADA_VERSION="${PROJECT_VERSION}")
target_include_directories(armada_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armada_app PUBLIC armada_output PRIVATE armada_plants armada_report yaml-cpp nlohmann_json::nlohmann_json Threads::Threads armada_warnings)

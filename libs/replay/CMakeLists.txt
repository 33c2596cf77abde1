# armada_replay: reads run.mcap back (CSV export, HTML report). Decodes with the DDS
# layer's cdr_decoder (no DDS entities).
add_library(armada_replay STATIC src/replay.cpp)
target_include_directories(armada_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armada_replay PRIVATE armada_record armada_report armada_dds armada_output armada_scenario armada_warnings)

# armada_laws: controller laws from shared libraries (include/armada/law_plugin.h, loaded
# with dlopen). libs/plants' registry holds its loader, so every program that parses
# scenarios with plant_engines() (simulate, sweep, compare, the follower service) loads them.
add_library(armada_laws STATIC src/plugin_law.cpp)
target_include_directories(armada_laws PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(armada_laws PUBLIC armada_core PRIVATE ${CMAKE_DL_LIBS} armada_warnings)

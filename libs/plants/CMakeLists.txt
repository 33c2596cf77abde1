# armada_plants: every plant engine behind one factory (builtin RK4, MuJoCo). The core and
# the controller never see MuJoCo; the app, the scenario checks and the services use this.
add_library(armada_plants STATIC src/plants.cpp)
target_include_directories(armada_plants PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armada_plants PUBLIC armada_core PRIVATE armada_mujoco armada_laws armada_warnings)

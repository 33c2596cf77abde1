# armada_mujoco: MuJoCo (libmujoco-dev 2.2.2) as a plant engine: the MJCF generator, user
# models checked against the follower's arm, and the engine. Its headers do not include
# MuJoCo's; only this library links it.
add_library(armada_mujoco STATIC src/mjcf.cpp src/model.cpp src/plant.cpp)
target_include_directories(armada_mujoco PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armada_mujoco PUBLIC armada_core PRIVATE mujoco::mujoco spdlog::spdlog armada_warnings)

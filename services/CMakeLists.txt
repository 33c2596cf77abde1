add_executable(armada armada/main.cpp)
target_link_libraries(armada PRIVATE armada_app CLI11::CLI11 armada_warnings)

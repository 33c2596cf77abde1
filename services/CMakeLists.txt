add_executable(armada armada/main.cpp armada/run_commands.cpp armada/offline_commands.cpp)
target_link_libraries(armada PRIVATE armada_app armada_services armada_replay armada_plants CLI11::CLI11 armada_warnings)

foreach(service leader plant follower topology logger host)
  add_executable(armada-${service} ${service}/main.cpp)
  target_link_libraries(armada-${service} PRIVATE armada_services armada_warnings)
endforeach()

# armada_dds: RAII handles, QoS, typed readers/writers and Asio-posted status
# events over Cyclone DDS's C API.
add_library(armada_dds STATIC
  src/cdr.cpp
  src/config.cpp
  src/entity.cpp
  src/error.cpp
  src/events.cpp
  src/log.cpp
  src/participant.cpp
  src/qos.cpp
  src/reader.cpp
  src/waitset.cpp
  src/writer.cpp)
target_include_directories(armada_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Public headers include dds/dds.h, armada.h (types.hpp) and Boost.Asio (events.hpp).
target_link_libraries(armada_dds
  PUBLIC CycloneDDS::ddsc armada_idl armada_asio
  PRIVATE spdlog::spdlog armada_warnings)
target_compile_features(armada_dds PUBLIC cxx_std_20)

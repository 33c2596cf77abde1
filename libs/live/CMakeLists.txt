# armada_live: a Foxglove WebSocket server (foxglove.websocket.v1, Boost.Beast) on its own
# thread, plus the built-in live page it serves at /. Knows nothing of DDS: it forwards bytes.
# The page (src/live.html) is embedded at configure time; editing it re-runs CMake.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/live.html)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/src/live.html ARMADA_LIVE_PAGE)
string(FIND "${ARMADA_LIVE_PAGE}" ")armada_page\"" _armada_page_delim)
if(NOT _armada_page_delim EQUAL -1)
  message(FATAL_ERROR "libs/live/src/live.html must not contain the raw-string delimiter )armada_page\"")
endif()
set(ARMADA_LIVE_PAGE_LITERAL "R\"armada_page(${ARMADA_LIVE_PAGE})armada_page\"")
configure_file(src/page.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/live_page.cpp @ONLY)

add_library(armada_live STATIC
  src/config.cpp
  src/client.cpp
  src/foxglove.cpp
  src/http_session.cpp
  src/server.cpp
  src/snapshot.cpp
  src/stats_json.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/live_page.cpp)
target_include_directories(armada_live PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# nlohmann_json is PUBLIC because stats_json.hpp returns a nlohmann::json.
target_link_libraries(armada_live
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE armada_asio spdlog::spdlog armada_warnings)
target_compile_features(armada_live PUBLIC cxx_std_20)
# The page is one long string literal (longer than ISO's minimum limit; GCC has none).
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/live_page.cpp PROPERTIES COMPILE_OPTIONS -Wno-overlength-strings)

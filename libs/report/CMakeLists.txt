# armada_report: one self-contained HTML report (inline CSS, inline SVG plots, optional inline
# hover script) from plain data. Standard library only.
add_library(armada_report STATIC
  src/axis.cpp
  src/svg.cpp
  src/time_plot.cpp
  src/path_plot.cpp
  src/event_timeline.cpp
  src/html.cpp
  src/synthetic.cpp)
target_include_directories(armada_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armada_report PRIVATE armada_warnings)

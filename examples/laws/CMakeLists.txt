# An example controller-law plugin (include/armada/law_plugin.h): a task-space PID.
# Copy this folder to start your own. Inside armada's build it is the target
# armada_example_law (build/lib/libtask_pid.so); on its own:
#   cmake -S examples/laws -B build-law -DARMADA_INCLUDE_DIR=/path/to/armada/include && cmake --build build-law
cmake_minimum_required(VERSION 3.25)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(task_pid_law LANGUAGES C)
  set(ARMADA_INCLUDE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../../include" CACHE PATH "armada's include/ (law_plugin.h)")
else()
  set(ARMADA_INCLUDE_DIR "${PROJECT_SOURCE_DIR}/include")
endif()

add_library(armada_example_law MODULE task_pid.c)
set_target_properties(armada_example_law PROPERTIES OUTPUT_NAME task_pid PREFIX "lib" C_STANDARD 11 C_STANDARD_REQUIRED ON
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib C_VISIBILITY_PRESET hidden)
target_include_directories(armada_example_law PRIVATE ${ARMADA_INCLUDE_DIR})
target_compile_options(armada_example_law PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(armada_example_law PRIVATE m)

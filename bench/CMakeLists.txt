# Benchmarks: their own target, never part of the tests. Run: build/bin/armada_bench
find_package(benchmark REQUIRED)
add_executable(armada_bench bench_core.cpp)
target_link_libraries(armada_bench PRIVATE armada_scenario benchmark::benchmark armada_warnings)
target_include_directories(armada_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(armada_bench PRIVATE ARMADA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The host's pacing floor for bench/dds_realtime.py.
add_executable(armada_timer_floor timer_floor.cpp)
target_link_libraries(armada_timer_floor PRIVATE armada_warnings)

# Stands in for a run's services to measure the logger (bench/logger_throughput.py).
add_executable(armada_logger_blast logger_blast.cpp)
target_link_libraries(armada_logger_blast PRIVATE armada_services CLI11::CLI11 armada_warnings)

# MuJoCo plants vs the builtin plant, measured in the same run: build/bin/armada_bench_mujoco
add_executable(armada_bench_mujoco bench_mujoco.cpp)
target_link_libraries(armada_bench_mujoco PRIVATE armada_scenario armada_plants benchmark::benchmark armada_warnings)
target_include_directories(armada_bench_mujoco PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(armada_bench_mujoco PRIVATE ARMADA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# publish() cost of the live server (libs/live): no client / a reading one / a stuck one.
add_executable(armada_live_bench live_publish.cpp)
target_include_directories(armada_live_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/live)
target_link_libraries(armada_live_bench PRIVATE armada_live armada_asio CLI11::CLI11 spdlog::spdlog armada_warnings)
# Issue #28's sub-step and thread figures against baselines of the same run: build/bin/armada_bench_speed
add_executable(armada_bench_speed bench_speed.cpp)
target_link_libraries(armada_bench_speed PRIVATE armada_scenario armada_plants benchmark::benchmark armada_warnings)
target_include_directories(armada_bench_speed PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(armada_bench_speed PRIVATE ARMADA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

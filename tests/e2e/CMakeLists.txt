find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME e2e.simulate_outputs
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/simulate_outputs.py $<TARGET_FILE:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/simulate_outputs)
set_tests_properties(e2e.simulate_outputs PROPERTIES LABELS e2e TIMEOUT 300)

add_executable(armada_inject armada_inject.cpp)
target_link_libraries(armada_inject PRIVATE armada_services CLI11::CLI11 armada_warnings)
add_executable(armada_forge armada_forge.cpp)
target_link_libraries(armada_forge PRIVATE armada_services CLI11::CLI11 armada_warnings)

# One driver per case in dds/ (dds/dds_common.py: the command line, armada run, services by
# hand); the Python harness they share is tests/support/harness.py.
foreach(case lockstep_equals_simulate observer mixed_dof mixed_laws topology_change two_runs late_follower killed_service bad_samples realtime forged mujoco diverged)
  add_test(NAME e2e.dds.${case}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dds/${case}.py $<TARGET_FILE_DIR:armada>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/dds_${case})
  set_tests_properties(e2e.dds.${case} PROPERTIES LABELS e2e TIMEOUT 600)
endforeach()
# The same with every service in a process of its own.
foreach(case lockstep_equals_simulate observer mixed_dof mixed_laws topology_change two_runs faults mujoco diverged)
  set(name e2e.dds.${case}.per_service)
  if(case STREQUAL "faults")
    set(name e2e.faults.lossy_lockstep.per_service)
  endif()
  add_test(NAME ${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dds/${case}.py $<TARGET_FILE_DIR:armada>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/dds_${case}_per_service --processes per-service)
  set_tests_properties(${name} PROPERTIES LABELS e2e TIMEOUT 600)
endforeach()
add_test(NAME e2e.faults.lossy_lockstep
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dds/faults.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/dds_faults)
set_tests_properties(e2e.faults.lossy_lockstep PROPERTIES LABELS "e2e;faults" TIMEOUT 600)
# Faults on the leader-estimate links and on the plant links (torque, joint state), both layouts.
foreach(layout single per-service)
  set(name e2e.faults.links)
  if(layout STREQUAL "per-service")
    set(name e2e.faults.links.per_service)
  endif()
  add_test(NAME ${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dds/link_faults.py $<TARGET_FILE_DIR:armada>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/dds_link_faults_${layout} --processes ${layout})
  set_tests_properties(${name} PROPERTIES LABELS "e2e;faults" TIMEOUT 600)
endforeach()
# Wall-clock pacing is judged against simulate: keep other heavy tests off the cores meanwhile.
set_tests_properties(e2e.dds.realtime PROPERTIES RUN_SERIAL TRUE)
add_test(NAME faults.sweep_dds
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dds/sweep_dds.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/dds_sweep)
set_tests_properties(faults.sweep_dds PROPERTIES LABELS "e2e;faults" TIMEOUT 600)
# One crash-and-restart run per service kind (scenario faults.crashes), one crash without
# restart (lockstep goes on without the dead controller), the shipped example with two
# crashes, and a plant that rejoins while the logger is down, in both layouts: every
# service in one process (the default; a dying service's participant is deleted) and a
# process per service (it exits as abruptly as a SIGKILL). Each lockstep case is
# byte-identical to simulate, also when run again with both cores busy.
foreach(layout single per-service)
  set(suffix "")
  if(layout STREQUAL "per-service")
    set(suffix ".per_service")
  endif()
  foreach(svc leader topology logger plant-2 follower-3 shipped logger-down-restart)
    add_test(NAME faults.crash.${svc}${suffix}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/crash_run.py ${svc} $<TARGET_FILE_DIR:armada>
              ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/crash_${svc}_${layout} --processes ${layout})
    set_tests_properties(faults.crash.${svc}${suffix} PROPERTIES LABELS "e2e;faults" TIMEOUT 300)
  endforeach()
  add_test(NAME faults.crash.follower-2_no_restart${suffix}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/crash_run.py follower-2 $<TARGET_FILE_DIR:armada>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/crash_follower-2_no_restart_${layout} --no-restart --processes ${layout})
  set_tests_properties(faults.crash.follower-2_no_restart${suffix} PROPERTIES LABELS "e2e;faults" TIMEOUT 300)
  add_test(NAME faults.crash.follower-3_realtime${suffix}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/crash_run.py follower-3 $<TARGET_FILE_DIR:armada>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/crash_follower-3_realtime_${layout} --realtime --processes ${layout})
  set_tests_properties(faults.crash.follower-3_realtime${suffix} PROPERTIES LABELS "e2e;faults" TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()
# A 60 s realtime run in both layouts keeps its memory (bench/soak.py, the soak benchmark's
# short version): fails when any process grows faster than 2 MB per minute over the second
# half (the lateness kept per tick grew 4.3 MB per minute in one process before 2026-12-23).
# Skipped (77, reason printed) when the process that grew most ran in a run that fell behind
# its real-time pace (deadline misses: another load on the machine queues samples).
add_test(NAME e2e.soak_60s
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/soak.py 60 --bin $<TARGET_FILE_DIR:armada> --every 2
          --max-growth-mb-per-min 2 --work ${CMAKE_CURRENT_BINARY_DIR}/soak)
set_tests_properties(e2e.soak_60s PROPERTIES LABELS e2e TIMEOUT 600 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
# SIGINT and SIGTERM stop a long run within seconds with 128 + signal, in both layouts.
add_test(NAME e2e.signals
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/signals.py $<TARGET_FILE_DIR:armada> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/signals)
set_tests_properties(e2e.signals PROPERTIES LABELS e2e TIMEOUT 600)
# MuJoCo plants through validate, mjcf, simulate, sweep and compare (short runs, in-process).
add_test(NAME e2e.mujoco_commands
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/mujoco_commands.py $<TARGET_FILE:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/mujoco_commands)
set_tests_properties(e2e.mujoco_commands PROPERTIES LABELS e2e TIMEOUT 300)
# A full disk (a tmpfs the test mounts; root, skipped otherwise): the file and errno on the
# terminal, exit 1, the partial recording readable.
add_test(NAME faults.full_disk
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/full_disk.py $<TARGET_FILE_DIR:armada> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/full_disk)
set_tests_properties(faults.full_disk PROPERTIES LABELS "e2e;faults" TIMEOUT 600 SKIP_RETURN_CODE 77)
# The exit status table for every executable (the run codes are checked by the tests of runs).
add_test(NAME e2e.exit_codes
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/exit_codes.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/exit_codes)
set_tests_properties(e2e.exit_codes PROPERTIES LABELS e2e TIMEOUT 300)
add_test(NAME e2e.force
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/force.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/force)
set_tests_properties(e2e.force PROPERTIES LABELS e2e TIMEOUT 300)
# Composite adaptation reaches its target on a few seeds (docs/laws.md has the 20-seed table).
add_test(NAME e2e.laws.composite_target
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/composite_target.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/composite_target)
set_tests_properties(e2e.laws.composite_target PROPERTIES LABELS e2e TIMEOUT 600)
add_test(NAME e2e.laws.plugin_errors
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/plugin_errors.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/plugin_errors)
set_tests_properties(e2e.laws.plugin_errors PROPERTIES LABELS e2e TIMEOUT 600)
add_test(NAME e2e.laws.compare_variants
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/compare_variants.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/compare_variants)
set_tests_properties(e2e.laws.compare_variants PROPERTIES LABELS e2e TIMEOUT 600)
# --threads N: the same bytes for any N (issue #28).
add_test(NAME e2e.simulate_threads
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/simulate_threads.py $<TARGET_FILE:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/simulate_threads)
set_tests_properties(e2e.simulate_threads PROPERTIES LABELS e2e TIMEOUT 300)
# Sharded sweeps (--shard I/N) merge to the unsharded bytes; every bad merge is refused.
add_test(NAME faults.sweep_shards
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_shards.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sweep_shards)
set_tests_properties(faults.sweep_shards PROPERTIES LABELS "e2e;faults" TIMEOUT 300)
add_test(NAME e2e.compare_shards
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/compare_shards.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/compare_shards)
set_tests_properties(e2e.compare_shards PROPERTIES LABELS e2e TIMEOUT 300)
# time.substep: auto recorded and reproducible, over DDS too; impossible tolerances refused (issue #28).
add_test(NAME e2e.substep_auto
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/substep_auto.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/substep_auto)
set_tests_properties(e2e.substep_auto PROPERTIES LABELS e2e TIMEOUT 300)

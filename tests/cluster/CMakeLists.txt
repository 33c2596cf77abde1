# A real Slurm on this machine (tests/support/slurm_cluster.py: munged, slurmctld, two slurmd
# under a temporary folder with ports of their own): deploy/slurm/*.sbatch and srun. Needs
# root and the Debian packages slurm-wlm and munge (deploy/install-test-deps.sh); skips (77)
# otherwise, or when the daemons do not start, the reason printed.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME cluster.slurm_sweep
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/slurm_sweep.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/slurm_sweep)
set_tests_properties(cluster.slurm_sweep PROPERTIES LABELS "cluster;e2e" TIMEOUT 600 SKIP_RETURN_CODE 77)
add_test(NAME cluster.slurm_launch
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/slurm_launch.py $<TARGET_FILE_DIR:armada>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/slurm_launch --duration 2)
set_tests_properties(cluster.slurm_launch PROPERTIES LABELS "cluster;multihost;e2e" TIMEOUT 600 SKIP_RETURN_CODE 77)

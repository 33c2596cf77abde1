#!/usr/bin/env bash
# One multi-host run (a scenario with a hosts section) as one Slurm job: one task per host
# armada starts, each `armada launch --host-from-env` (docs/cluster.md). Every task derives
# the same run id and domain from the file; the logger's host writes summary.json,
# trajectory.csv and run.mcap into OUT, every other host its logs into OUT/hosts/NAME.
#
#   sbatch --nodes=2 --ntasks=2 --ntasks-per-node=1 deploy/slurm/run.sbatch SCENARIO OUT [armada launch options...]
#
# Which task runs which host: the host named after the task's node (SLURMD_NODENAME), else
# task SLURM_PROCID runs the SLURM_PROCID-th host of the hosts section (Slurm numbers the
# tasks in the order of its node list, `scontrol show hostnames "$SLURM_JOB_NODELIST"`).
# Each host's `address` must be its node's. armada: $ARMADA if set, else `armada` on PATH.
#SBATCH --job-name=armada-run
#SBATCH --output=slurm-%x-%j.out
set -euo pipefail
armada=${ARMADA:-armada}
[ $# -ge 2 ] || { echo "usage: sbatch --ntasks=K deploy/slurm/run.sbatch SCENARIO OUT [armada launch options...]" >&2; exit 2; }
scenario=$1 out=$2
shift 2
# --kill-on-bad-exit: a host that fails ends the others at once (they would wait for it).
exec srun --kill-on-bad-exit=1 "$armada" launch "$scenario" --host-from-env --out "$out" "$@"

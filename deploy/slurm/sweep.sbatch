#!/usr/bin/env bash
# A delay x loss sweep as a Slurm array job: task I of N runs shard I/N of the grid
# (armada sweep --shard, its cells c with c mod N = I) into OUT/shards; a job that depends
# on the whole array (afterok) merges the shards into OUT/sweep.csv and OUT/sweep.html,
# the bytes one unsharded `armada sweep` writes. One command line (docs/cluster.md):
#
#   jid=$(sbatch --parsable --array=0-3 deploy/slurm/sweep.sbatch SCENARIO OUT --delay 0,0.02 --loss 0,0.2) &&
#     sbatch --dependency=afterok:$jid deploy/slurm/sweep.sbatch merge OUT
#
# Usage (as the job's script):
#   sweep.sbatch SCENARIO OUT [armada sweep options...]   in an array task: its shard
#   sweep.sbatch merge OUT [--force]                       after the array: the merge
# OUT must be on a file system every node sees. armada: $ARMADA if set, else `armada` on
# PATH (sbatch passes the submitting shell's environment on). With --cpus-per-task C a
# task runs its cells on C threads (--jobs C). --force replaces an earlier sweep's files.
#SBATCH --job-name=armada-sweep
#SBATCH --output=slurm-%x-%A_%a.out
set -euo pipefail
armada=${ARMADA:-armada}

if [ "${1:-}" = merge ]; then
  [ $# -ge 2 ] || { echo "usage: sweep.sbatch merge OUT [--force]" >&2; exit 2; }
  exec "$armada" sweep merge "$2" "$2/shards" "${@:3}"
fi
[ $# -ge 2 ] || { echo "usage: sweep.sbatch SCENARIO OUT [armada sweep options...] (as an array job), or: sweep.sbatch merge OUT" >&2; exit 2; }
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ] || [ -z "${SLURM_ARRAY_TASK_COUNT:-}" ]; then
  echo "sweep.sbatch: not an array task (SLURM_ARRAY_TASK_ID unset): submit it with sbatch --array=0-(N-1)" >&2
  exit 2
fi
if [ "${SLURM_ARRAY_TASK_MIN:-0}" != 0 ] || [ "${SLURM_ARRAY_TASK_MAX:-}" != $((SLURM_ARRAY_TASK_COUNT - 1)) ]; then
  echo "sweep.sbatch: the array must be 0-(N-1) (got ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?} of ${SLURM_ARRAY_TASK_COUNT} tasks)" >&2
  exit 2
fi
scenario=$1 out=$2
shift 2
jobs=()
[ -z "${SLURM_CPUS_PER_TASK:-}" ] || jobs=(--jobs "$SLURM_CPUS_PER_TASK")
exec "$armada" sweep "$scenario" --out "$out/shards" --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" "${jobs[@]}" "$@"

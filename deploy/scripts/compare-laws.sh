#!/bin/sh
# The laws compared on Example 4.1 (recommended preset, unknown Theta), 20 seeds, fault-free and
# with 50 ms delay and 20 % loss on every neighbour link: the tables of docs/laws.md.
# usage: deploy/scripts/compare-laws.sh [BUILD_DIR]   (default: build; the example plugin is BUILD_DIR/lib/libtask_pid.so)
set -eu
here=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:-$here/build}" && pwd)
armada="$build/bin/armada"
plugin="$build/lib/libtask_pid.so"
for faults in "" "faults={links: [{links: neighbours, delay: 0.05, loss: 0.2}]}"; do
  if [ -z "$faults" ]; then echo "## fault-free"; set --; else echo "## 50 ms delay, 20 % loss on every neighbour link"; set -- --set "$faults"; fi
  "$armada" compare "$here/deploy/scenarios/paper-example-4.1-recommended.yaml" --seeds 1-20 "$@" \
    --variant "paper: follower_defaults.controller.law=paper" \
    --variant "composite: follower_defaults.controller.law=composite;follower_defaults.controller.composite={gain: 1200, filter: 40}" \
    --variant "pd: follower_defaults.controller={law: pd, pd: {kp: 300, kd: 60, joint_damping: 5}}" \
    --variant "plugin task-pid: follower_defaults.controller={law: plugin, library: $plugin, config: {kp: 300, kd: 60, ki: 300, joint_damping: 5, integral_limit: 1}}"
  echo
done

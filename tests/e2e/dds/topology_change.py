#!/usr/bin/env python3
"""e2e.dds.topology_change: A topology change at t = 1 s (tests/scenarios/topology-change.yaml): lockstep equals
simulate byte for byte, and follower 2 gets version 2 of its neighbour list at the
change's step.

usage: topology_change.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import json
import os
import re

from dds_common import src, work, check, finish, run_facts, simulate, run_armada

scen = os.path.join(src, "tests/scenarios/topology-change.yaml")
out = os.path.join(work, "run")
r = run_armada(out, "--mode", "lockstep", scenario=scen)
check(r.returncode == 0, "armada run exits 0: " + r.stderr[-500:])
ref = simulate(3, os.path.join(work, "sim"), scenario=scen)
check(open(os.path.join(out, "trajectory.csv")).read() == ref,
      "with a topology change at t = 1 s, lockstep equals simulate byte for byte")
change_at = float(re.search(r"^  changes:.*\n    - at: (\S+)", open(scen).read(), re.M).group(1))
step = run_facts(json.load(open(os.path.join(out, "summary.json")))).step
log = open(os.path.join(out, "logs", "follower-2.log")).read()
check(f"neighbour list version 2 (from step {round(change_at / step)})" in log,
      f"follower 2 got version 2 of its neighbour list, from the change at t = {change_at} s")

finish()

#!/usr/bin/env python3
"""e2e.dds.mujoco: MuJoCo plants (the paper's example, known parameters) over DDS: the plant service
integrates with MuJoCo, and lockstep equals simulate byte for byte.

usage: mujoco.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import os

from dds_common import src, work, check, finish, run_facts, simulate, run_armada

sc = os.path.join(src, "deploy/scenarios/paper-example-4.1-mujoco.yaml")
out = os.path.join(work, "mujoco")
r = run_armada(out, "--duration", "2", "--no-report", scenario=sc)
check(r.returncode == 0, "the MuJoCo run exits 0: " + r.stderr[-500:])
ref = simulate(2, os.path.join(work, "mujoco-sim"), scenario=sc)
check(open(os.path.join(out, "trajectory.csv")).read() == ref, "MuJoCo plants: lockstep trajectory.csv is byte-identical to simulate")
n = run_facts.of(out).followers
check(all("engine mujoco" in open(os.path.join(out, "logs", f"plant-{i}.log")).read() for i in range(1, n + 1)),
      f"every plant service ({n}) integrates with MuJoCo (its start event says so)")

finish()

#!/usr/bin/env python3
"""e2e.dds.mixed_dof: Followers with different numbers of links over DDS: lockstep equals simulate byte for
byte, and nothing diverges.

usage: mixed_dof.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import json
import os

from dds_common import src, work, check, finish, simulate, run_armada

sc = os.path.join(src, "deploy/scenarios/mixed-dof.yaml")
out = os.path.join(work, "mixed")
r = run_armada(out, "--duration", "6", "--no-report", scenario=sc)
check(r.returncode == 0, "mixed 2-/3-link run exits 0: " + r.stderr[-500:])
ref = simulate(6, os.path.join(work, "mixed-sim"), scenario=sc)
check(open(os.path.join(out, "trajectory.csv")).read() == ref, "mixed-DOF lockstep trajectory.csv is byte-identical to simulate")
fol = json.load(open(os.path.join(out, "summary.json")))["followers"]
check(all(not f["diverged"] for f in fol), "no follower diverges")

finish()

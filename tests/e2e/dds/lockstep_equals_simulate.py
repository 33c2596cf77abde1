#!/usr/bin/env python3
"""e2e.dds.lockstep_equals_simulate: A lockstep `armada run` of Example 4.1 (4 s) is byte-identical to `armada simulate`:
trajectory.csv, summary.json's followers and initial values; K + 1 steps; one log per
service of the catalog.

usage: lockstep_equals_simulate.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import json
import os

from dds_common import work, check, finish, run_facts, simulate, run_armada, catalog_services

out = os.path.join(work, "run")
r = run_armada(out, "--mode", "lockstep", "--duration", "4")
check(r.returncode == 0, "armada run exits 0: " + r.stderr[-500:])
ref = simulate(4, os.path.join(work, "sim"))
check(open(os.path.join(out, "trajectory.csv")).read() == ref, "lockstep trajectory.csv is byte-identical to simulate")
s = json.load(open(os.path.join(out, "summary.json")))
s2 = json.load(open(os.path.join(work, "sim", "summary.json")))
check(s["followers"] == s2["followers"] and s["initial"] == s2["initial"], "summary.json followers and initial agree")
facts = run_facts(s)
# A DDS run records steps 0..K: K + 1 of them.
check(s["run"]["mode"] == "dds-lockstep" and s["run"]["steps"] == facts.steps + 1, f"summary run: mode and steps ({facts.steps} + 1)")
logs = sorted(os.listdir(os.path.join(out, "logs")))
want = sorted(sv["name"] + ".log" for sv in catalog_services())
check(logs == want, f"one log per service of the catalog: {logs}")

finish()

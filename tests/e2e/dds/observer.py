#!/usr/bin/env python3
"""e2e.dds.observer: The distributed leader observer over DDS: only the followers with b_i > 0 get leader
samples, every follower publishes its estimate at every step, and the run equals simulate
byte for byte.

usage: observer.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import csv
import json
import os
import subprocess

from dds_common import armada, src, work, check, finish, run_facts, simulate, run_armada, leader_informed

# Byte-identical to simulate, so the in-process 10% check against full information holds.
sc = os.path.join(src, "deploy/scenarios/paper-example-4.1-observer.yaml")
out = os.path.join(work, "obs")
r = run_armada(out, "--duration", "4", scenario=sc)
check(r.returncode == 0, "observer run exits 0: " + r.stderr[-500:])
ref = simulate(4, os.path.join(work, "obs-sim"), scenario=sc)
check(open(os.path.join(out, "trajectory.csv")).read() == ref, "observer lockstep trajectory.csv is byte-identical to simulate")
csvdir = os.path.join(work, "obs-csv")
e = subprocess.run([armada, "export", "--force", os.path.join(out, "run.mcap"), "--csv", csvdir], capture_output=True, text=True)
check(e.returncode == 0, "export of the observer run: " + e.stderr[-300:])
got = {}
for row in csv.DictReader(open(os.path.join(csvdir, "ServiceEvent.csv"))):
    if row["kind"] == "stopped" and "leader samples" in row["text"]:
        got[int(row["id"])] = int(float(row["value"]))
facts = run_facts(json.load(open(os.path.join(out, "summary.json"))))
informed = leader_informed(sc)
want = {i: facts.steps + 1 if i in informed else 0 for i in range(1, facts.followers + 1)}
check(informed and len(informed) < facts.followers and got == want,
      f"leader samples received per follower: {got}, want {want} (only the b_i > 0 followers {sorted(informed)})")
for i in range(1, facts.followers + 1):
    n = sum(1 for _ in open(os.path.join(csvdir, f"LeaderEstimate_{i}.csv"))) - 1
    check(n == facts.steps + 1, f"follower {i} published its leader estimate at every step ({n})")

finish()

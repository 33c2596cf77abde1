#!/usr/bin/env python3
"""e2e.dds.diverged: a lockstep run over DDS whose followers diverge (the printed gains,
seed 1) is byte-identical to simulate, exits 5 like simulate, and says so on the terminal
(`DIVERGED: follower 2 at t = 0.309 s, ...`, `completed, a follower DIVERGED`) and in
summary.json (run.diverged), with run.exact still true.

usage: diverged.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import json
import os

from dds_common import armada, check, finish, harness, paper, run_armada, work

out = os.path.join(work, "diverged")
r = run_armada(out, "--duration", "4", "--seed", "1", "--no-report")
check(r.returncode == 5, f"armada run exits 5 when a follower diverged (got {r.returncode}): {r.stderr[-500:]}")
sim = os.path.join(work, "diverged-sim")
rs = harness.run(armada, "simulate", "--force", paper, "--seed", "1", "--duration", "4", "--out", sim)
check(rs.returncode == 5, f"simulate exits 5 too (got {rs.returncode})")
first = json.load(open(os.path.join(sim, "summary.json")))["run"]["diverged"][0]
named = f"DIVERGED: follower {first['id']} at t = {first['at']:g} s"
check(named in r.stdout and "completed, a follower DIVERGED" in r.stdout, f"the terminal names the diverged followers ({named}): " + r.stdout[-400:])
check(open(os.path.join(out, "trajectory.csv")).read() == open(os.path.join(sim, "trajectory.csv")).read(),
      "the diverging run's trajectory.csv is byte-identical to simulate")
s = json.load(open(os.path.join(out, "summary.json")))
div = sorted(d["id"] for d in s["run"]["diverged"])
expected = sorted(d["id"] for d in json.load(open(os.path.join(sim, "summary.json")))["run"]["diverged"])
check(div == expected and 2 in div, f"summary.json run.diverged lists simulate's followers {expected} (got {div})")
check(s["run"].get("exact") is True, "the run is still exact (divergence is a result of the law, not of the transport)")
finish()

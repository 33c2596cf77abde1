#!/usr/bin/env python3
"""e2e.dds.two_runs: Two `armada run` at once: each equals simulate (runs are isolated by domain and
partition).

usage: two_runs.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import os
import subprocess

from dds_common import armada, work, paper, processes, check, finish, simulate

ref = simulate(3, os.path.join(work, "sim"))
outs = [os.path.join(work, f"run{k}") for k in (1, 2)]
procs = [subprocess.Popen([armada, "run", paper, "--out", o, "--duration", "3", "--no-progress", "--force", "--processes", processes],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for o in outs]
for k, p in enumerate(procs):
    _, err = p.communicate(timeout=300)
    check(p.returncode == 0, f"run {k + 1} exits 0: {err[-300:]}")
for k, o in enumerate(outs):
    check(open(os.path.join(o, "trajectory.csv")).read() == ref, f"run {k + 1} equals simulate while the other runs")

finish()

#!/usr/bin/env python3
"""How lockstep in one process scales with the network: random directed graphs with a
spanning tree rooted at the leader, of N followers each (the paper's four arms in turn,
the recommended gains), run with `armada run --processes single` and `armada simulate`.
Prints the step time and the cost per follower-step, and the ratio of the largest
network's cost per follower-step to the smallest's. Not a test: it prints figures.

usage: bench/lockstep_scale.py [BUILD_BIN] [DURATION_S] [N ...]   (default N: 4 16 64)
"""
import json
import os
import subprocess
import sys
import tempfile

bindir = sys.argv[1] if len(sys.argv) > 1 else "build/bin"
duration = float(sys.argv[2]) if len(sys.argv) > 2 else 2.0
sizes = [int(n) for n in sys.argv[3:]] or [4, 16, 64]
src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
armada = os.path.join(bindir, "armada")
work = tempfile.mkdtemp(prefix="armada-bench-scale-")
sys.path.insert(0, os.path.join(src, "tests", "support"))
import random_network  # noqa: E402


def scenario(n, seed):
    """A random spanning tree rooted at the leader plus a few more links, seeded."""
    return random_network.write(src, n, seed, duration, os.path.join(work, f"scale-{n}.yaml"))


def step_us(cmd, out):
    r = subprocess.run(cmd + ["--out", out], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({r.returncode}): {(r.stdout + r.stderr)[-2000:]}")
    run = json.load(open(os.path.join(out, "summary.json")))["run"]
    return run["wall_seconds"] / run["steps"] * 1e6


print(f"Lockstep in one process, random spanning-tree networks, {duration:g} s simulated, {os.cpu_count()} cores")
print(f"  {'N':>4} {'in-process [us]':>16} {'one process [us]':>17} {'per follower-step [us]':>23} {'x in-process':>13}")
per = {}
for n in sizes:
    path = scenario(n, seed=n)
    sim = step_us([armada, "simulate", "--force", path], os.path.join(work, f"sim-{n}"))
    one = step_us([armada, "run", path, "--mode", "lockstep", "--no-progress", "--no-report", "--processes", "single"],
                  os.path.join(work, f"run-{n}"))
    per[n] = one / n
    print(f"  {n:>4} {sim:>16.1f} {one:>17.1f} {per[n]:>23.2f} {one / sim:>13.2f}")
lo, hi = min(sizes), max(sizes)
print(f"  cost per follower-step at N = {hi} / at N = {lo}: {per[hi] / per[lo]:.2f}")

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
import random
import re
import subprocess
import sys
import tempfile

bindir = sys.argv[1] if len(sys.argv) > 1 else "build/bin"
duration = float(sys.argv[2]) if len(sys.argv) > 2 else 2.0
sizes = [int(n) for n in sys.argv[3:]] or [4, 16, 64]
src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
armada = os.path.join(bindir, "armada")
work = tempfile.mkdtemp(prefix="armada-bench-scale-")
base = open(os.path.join(src, "deploy/scenarios/paper-example-4.1-recommended.yaml")).read()
head = base[: base.index("graph:")]
defaults = base[base.index("follower_defaults:"): base.index("followers:")]
arms = re.findall(r"  - id: \d+\n((?:    .*\n)+)", base[base.index("followers:"):])
assert len(arms) == 4, "the recommended preset has four followers"


def scenario(n, seed):
    """A random spanning tree rooted at the leader plus a few more links, seeded."""
    rng = random.Random(seed)
    a = [[0] * n for _ in range(n)]
    for i in range(1, n):
        a[i][rng.randrange(i)] = 1  # follower i hears an earlier one: a spanning tree
        if rng.random() < 0.3:
            j = rng.randrange(n)
            if j != i:
                a[i][j] = 1
    b = [1] + [1 if rng.random() < 0.1 else 0 for _ in range(n - 1)]
    text = head.replace("name: paper-example-4.1-recommended", f"name: scale-{n}")
    text = re.sub(r"duration: [0-9.]+", f"duration: {duration:g}", text)
    text += "graph:\n  adjacency:\n" + "".join(f"    - {row}\n" for row in a) + f"  leader_weights: {b}\n"
    text += defaults + "followers:\n"
    text += "".join(f"  - id: {i + 1}\n" + arms[i % 4] for i in range(n))
    text += "output:\n  sample_period: 0.01\n"
    path = os.path.join(work, f"scale-{n}.yaml")
    open(path, "w").write(text)
    return path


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

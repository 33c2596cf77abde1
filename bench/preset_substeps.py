#!/usr/bin/env python3
"""Every preset at its own time.substep against the same preset at 0.1 ms (what every
preset used before issue #28), in the same run: the wall time of `armada simulate` for
each, their ratio, and the largest end-effector deviation |x - x(0.1 ms)| over the run
(trajectory.csv, every sample period). Prints the load average before and after: a figure
taken on a busy machine is an upper bound on the time. Not a test: it prints figures.

usage: bench/preset_substeps.py [BUILD_BIN] [PRESET ...]   (default: every preset)
"""
import csv
import glob
import json
import math
import os
import subprocess
import sys
import tempfile

bindir = sys.argv[1] if len(sys.argv) > 1 else "build/bin"
src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
presets = sys.argv[2:] or sorted(glob.glob(os.path.join(src, "deploy/scenarios/*.yaml")))
armada = os.path.join(bindir, "armada")
work = tempfile.mkdtemp(prefix="armada-bench-substeps-")


def load():
    return open("/proc/loadavg").read().split()[:3]


def simulate(path, out, extra=()):
    r = subprocess.run([armada, "simulate", path, "--force", "--out", out, *extra], capture_output=True, text=True)
    if r.returncode not in (0, 5):  # 5: a follower diverged (a result, compared as the rest)
        sys.exit(f"armada simulate {path} {' '.join(extra)} failed ({r.returncode}): {r.stderr[-1500:]}")
    s = json.load(open(os.path.join(out, "summary.json")))
    with open(os.path.join(out, "trajectory.csv")) as f:
        rows = [(r["t"], r["follower"], float(r["x_1"]), float(r["x_2"])) for r in csv.DictReader(f)]
    return s, rows


print(f"presets at their sub-step vs at 0.1 ms, `armada simulate`, load average before: {' '.join(load())}, {os.cpu_count()} cores")
print(f"  {'preset':<44} {'sub-step':>9} {'wall':>8} {'wall 0.1 ms':>12} {'speed-up':>9} {'max |dx| [m]':>13}")
for path in presets:
    name = os.path.basename(path)
    if "two-hosts" in name:  # the same scenario as Example 4.1 with a hosts section
        continue
    sa, a = simulate(path, os.path.join(work, name + "-preset"))
    sb, b = simulate(path, os.path.join(work, name + "-0.1ms"), ["--set", "time.substep=0.0001"])
    assert [r[:2] for r in a] == [r[:2] for r in b], f"{name}: the two runs wrote different rows"
    dx = max((math.hypot(p[2] - q[2], p[3] - q[3]) for p, q in zip(a, b)), default=0.0)
    if not all(math.isfinite(p[2]) for p in a):
        dx = float("nan")
    wa, wb = sa["run"]["wall_seconds"], sb["run"]["wall_seconds"]
    sub = sa["scenario"]["substep"]
    print(f"  {name:<44} {sub * 1e3:>6.3g} ms {wa:>7.3f}s {wb:>11.3f}s {wb / wa:>8.2f}x {dx:>13.2e}")
print(f"load average after: {' '.join(load())}")

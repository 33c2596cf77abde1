#!/usr/bin/env python3
"""e2e.simulate_threads: `armada simulate --threads N` steps the followers of each exchange
step on N threads and writes the same bytes for any N (trajectory.csv, and summary.json but
for its wall time and run.threads); the default is 1 thread for a small network (Example 4.1)
and the cores for a large one; a bad count is refused naming the option.

usage: simulate_threads.py ARMADA SOURCE_DIR WORK_DIR
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402
import random_network  # noqa: E402
from harness import check, finish  # noqa: E402

armada, src, work = sys.argv[1:4]
os.makedirs(work, exist_ok=True)
net = random_network.write(src, 20, seed=20, duration=2.0, path=os.path.join(work, "net-20.yaml"), substep="0.0001")


def outputs(out):
    s = harness.load_json(os.path.join(out, "summary.json"))
    threads = s["run"].pop("threads", None)
    for k in ("wall_seconds", "real_time_factor"):
        s["run"].pop(k)
    return harness.read(os.path.join(out, "trajectory.csv")), s, threads


ref = None
for n in ("1", "2", "3"):
    out = os.path.join(work, f"t{n}")
    harness.simulate(armada, net, out, extra=["--threads", n])
    csv, summary, threads = outputs(out)
    check(threads == int(n), f"--threads {n}: summary.json run.threads is {threads}")
    if ref is None:
        ref = (csv, summary)
        check(csv.count("\n") > 20 * 200, "the 20-follower run wrote its rows")
    else:
        check(csv == ref[0], f"--threads {n}: trajectory.csv is byte-identical to --threads 1")
        check(summary == ref[1], f"--threads {n}: summary.json equals --threads 1's but for the wall time")

cores = os.cpu_count() or 1
harness.simulate(armada, net, os.path.join(work, "default"))
csv, summary, threads = outputs(os.path.join(work, "default"))
check(threads == (min(cores, 20) if cores > 1 else 1), f"20 followers at 10 sub-steps per step on {cores} cores: default threads {threads}")
check(csv == ref[0], "the default thread count writes the same bytes")
harness.simulate(armada, os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml"), os.path.join(work, "ex41"), duration="1")
check(harness.load_json(os.path.join(work, "ex41", "summary.json"))["run"]["threads"] == 1,
      "Example 4.1 (4 followers) steps on one thread by default")
bad = harness.run(armada, "simulate", net, "--out", os.path.join(work, "bad"), "--threads", "0")
check(bad.returncode != 0 and "--threads" in bad.stderr, "--threads 0 is refused naming the option: " + bad.stderr[-200:])
finish()

#!/usr/bin/env python3
"""Realtime Example 4.1 at RTF 1, every service its own process, against the host's pacing
floor measured in the same run (one process that only wakes up every period). Prints the
wake-up lateness (p50, p99, max) of every paced service, the deadline misses, and the
ratios to the floor. Not a test: it prints figures.

usage: bench/dds_realtime.py [BUILD_BIN] [DURATION_S]
"""
import json
import os
import subprocess
import sys
import tempfile

bindir = sys.argv[1] if len(sys.argv) > 1 else "build/bin"
duration = float(sys.argv[2]) if len(sys.argv) > 2 else 30.0
src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
scenario = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
work = tempfile.mkdtemp(prefix="armada-bench-rt-")

floor = subprocess.run([os.path.join(bindir, "armada_timer_floor"), "1000", str(min(duration, 10.0))],
                       check=True, capture_output=True, text=True).stdout.split()
floor = dict(zip(floor[0::2], map(float, floor[1::2])))

out = os.path.join(work, "rt")
subprocess.run([os.path.join(bindir, "armada"), "run", scenario, "--mode", "realtime", "--duration", str(duration),
                "--out", out, "--no-progress"], check=True, capture_output=True)
run = json.load(open(os.path.join(out, "summary.json")))["run"]

print(f"Example 4.1 realtime at RTF 1, {duration:g} s, 1 ms period, {os.cpu_count()} cores")
print(f"  host floor (bare 1 ms timer loop):  p50 {floor['p50_us']:7.0f} us  p99 {floor['p99_us']:7.0f} us  max {floor['max_us']:7.0f} us")
for t in run["timing"]:
    print(f"  {t['service']:<12} p50 {t['lateness_p50_us']:7.0f} us  p99 {t['lateness_p99_us']:7.0f} us  max "
          f"{t['lateness_max_us']:7.0f} us  late inputs {t['late_inputs']:5d}  deadline misses {t['deadline_missed']}")
worst = lambda key: max(t[key] for t in run["timing"])
print(f"  worst p50 / floor p50: {worst('lateness_p50_us') / max(floor['p50_us'], 1):5.1f}   "
      f"worst p99 / floor p99: {worst('lateness_p99_us') / max(floor['p99_us'], 1):5.1f}")
print(f"  deadline misses in the run (every service, the logger too): {run['deadline_missed']}")

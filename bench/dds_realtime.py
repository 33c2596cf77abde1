#!/usr/bin/env python3
"""Realtime Example 4.1 at RTF 1 (one process, or --processes per-service) against the
host's pacing floor measured during the same run (armada_timer_floor: one process that only
wakes up every period, alongside). Prints the load average, the wake-up lateness (p50, p99,
max) of every paced service, the late inputs, the deadline misses, and the ratios to the
floor. Not a test: it prints figures (a figure taken while other work runs is an upper bound).

usage: bench/dds_realtime.py [BUILD_BIN] [DURATION_S] [single|per-service]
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

layout = sys.argv[3] if len(sys.argv) > 3 else "single"
load_before = open("/proc/loadavg").read().split()[:3]
# The floor runs during the run (started 1.5 s in: the leader announces the start 1 s ahead).
floor_p = subprocess.Popen(["sh", "-c", f"sleep 1.5; exec {os.path.join(bindir, 'armada_timer_floor')} 1000 {max(1.0, duration - 2):g}"],
                           stdout=subprocess.PIPE, text=True)
out = os.path.join(work, "rt")
subprocess.run([os.path.join(bindir, "armada"), "run", scenario, "--mode", "realtime", "--duration", str(duration),
                "--out", out, "--no-progress", "--no-report", "--processes", layout], check=True, capture_output=True)
floor = floor_p.communicate()[0].split()
floor = dict(zip(floor[0::2], map(float, floor[1::2])))
run = json.load(open(os.path.join(out, "summary.json")))["run"]

print(f"Example 4.1 realtime at RTF 1, {duration:g} s, 1 ms period, {layout}, {os.cpu_count()} cores; load average "
      f"{' '.join(load_before)} before, {' '.join(open('/proc/loadavg').read().split()[:3])} after")
print(f"  host floor (bare 1 ms timer loop, same time):  p50 {floor['p50_us']:7.0f} us  p99 {floor['p99_us']:7.0f} us  max {floor['max_us']:7.0f} us")
for t in run["timing"]:
    print(f"  {t['service']:<12} p50 {t['lateness_p50_us']:7.0f} us  p99 {t['lateness_p99_us']:7.0f} us  max "
          f"{t['lateness_max_us']:7.0f} us  late inputs {t['late_inputs']:5d}  deadline misses {t['deadline_missed']}")
worst = lambda key: max(t[key] for t in run["timing"])
print(f"  worst p50 / floor p50: {worst('lateness_p50_us') / max(floor['p50_us'], 1):5.1f}   "
      f"worst p99 / floor p99: {worst('lateness_p99_us') / max(floor['p99_us'], 1):5.1f}")
print(f"  deadline misses in the run (every service, the logger too): {run['deadline_missed']}")

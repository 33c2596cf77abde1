#!/usr/bin/env python3
"""Lockstep step time of Example 4.1 in both layouts, in one run: the in-process step
(`armada simulate`), every service in one process (`armada run --processes single`), every
service its own process (`--processes per-service`), and the DDS round trip of `ddsperf`
ping/pong on loopback. Rounds alternate the variants so that a shared, noisy machine
affects them alike; the medians and the ratios to the in-process step of the same round
are printed. Not a test: it prints figures.

usage: bench/lockstep_layouts.py [BUILD_BIN] [DURATION_S] [ROUNDS]
"""
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

bindir = sys.argv[1] if len(sys.argv) > 1 else "build/bin"
duration = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 3
src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
scenario = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
armada = os.path.join(bindir, "armada")
work = tempfile.mkdtemp(prefix="armada-bench-layouts-")


def step_us(out):
    run = json.load(open(os.path.join(out, "summary.json")))["run"]
    return run["wall_seconds"] / run["steps"] * 1e6


def simulate(k):
    out = os.path.join(work, f"sim-{k}")
    subprocess.run([armada, "simulate", "--force", scenario, "--duration", str(duration), "--out", out], check=True, capture_output=True)
    return step_us(out)


def lockstep(layout, k):
    out = os.path.join(work, f"{layout}-{k}")
    r = subprocess.run([armada, "run", scenario, "--mode", "lockstep", "--duration", str(duration), "--out", out, "--no-progress",
                        "--no-report", "--processes", layout], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"armada run --processes {layout} failed ({r.returncode}): {r.stderr[-2000:]}")
    return step_us(out)


def ddsperf_rtt_us():
    xml = os.path.join(work, "cyclone.xml")
    open(xml, "w").write(
        '<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>'
        "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
        '<Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>')
    env = dict(os.environ, CYCLONEDDS_URI="file://" + xml)
    pong = subprocess.Popen(["ddsperf", "-D", "5", "-i", "202", "pong"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ping = subprocess.run(["ddsperf", "-D", "4", "-i", "202", "ping"], env=env, capture_output=True, text=True)
    pong.wait()
    medians = [float(m) for m in re.findall(r" 50% ([0-9.]+)us", ping.stdout)]
    return 2 * statistics.median(medians[1:] or medians) if medians else float("nan")  # ddsperf prints half


rows = {"in-process": [], "single": [], "per-service": []}
for k in range(rounds):
    rows["in-process"].append(simulate(k))
    rows["single"].append(lockstep("single", k))
    rows["per-service"].append(lockstep("per-service", k))
rtt = ddsperf_rtt_us()
med = {name: statistics.median(v) for name, v in rows.items()}
ratio = {name: statistics.median(v / s for v, s in zip(vals, rows["in-process"])) for name, vals in rows.items()}
print(f"Example 4.1 lockstep, {duration:g} s simulated ({int(round(duration / 0.001))} steps), {rounds} alternated rounds, "
      f"{os.cpu_count()} cores")
print(f"  {'layout':<34} {'step [us]':>10} {'x in-process':>13} {'x real time':>12}")
for name, label in [("in-process", "in-process (armada simulate)"), ("single", "lockstep, one process"),
                    ("per-service", "lockstep, a process per service")]:
    print(f"  {label:<34} {med[name]:>10.1f} {ratio[name]:>13.2f} {1e3 / med[name]:>12.1f}")
print(f"  {'ddsperf round trip (loopback)':<34} {rtt:>10.1f} {'':>13} {'':>12}")
print(f"  per-service / single: {statistics.median(p / s for p, s in zip(rows['per-service'], rows['single'])):.2f}x")

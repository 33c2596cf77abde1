#!/usr/bin/env python3
"""What the live view costs a lockstep run (Example 4.1, every service in one process):
without --live, with --live and no client, and with --live and one client that subscribes to
every channel and then never reads (a hung viewer: its queue fills and it loses messages).
Rounds alternate the variants so that a shared, noisy machine affects them alike; prints the
median step time of each and its ratio to the run without --live. The target: the stuck
client costs at most 10 %. Not a test: it prints figures.

usage: bench/live_stuck_client.py [BUILD_BIN] [DURATION_S] [ROUNDS] [LIVE_RATE_HZ]
"""
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import threading

src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(src, "tests", "support"))
from ws_client import stuck_client  # noqa: E402

bindir = sys.argv[1] if len(sys.argv) > 1 else "build/bin"
duration = float(sys.argv[2]) if len(sys.argv) > 2 else 20.0
rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 3
rate = sys.argv[4] if len(sys.argv) > 4 else "100"
scenario = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
armada = os.path.join(bindir, "armada")
work = tempfile.mkdtemp(prefix="armada-bench-live-")


def run(variant, k):
    out = os.path.join(work, f"{variant}-{k}")
    cmd = [armada, "run", scenario, "--mode", "lockstep", "--duration", str(duration), "--out", out, "--force",
           "--no-progress", "--no-report"]
    if variant != "no-live":
        cmd += ["--live", "127.0.0.1:0", "--live-rate", rate]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines, client = [], []

    def pump():
        for line in p.stdout:
            lines.append(line)
            m = re.search(r"\(Foxglove: (ws://\S+)\)", line)
            if m and variant == "stuck-client":
                c = stuck_client(m.group(1))
                c.subscribe_all("TorqueCommand_4")
                client.append(c)

    t = threading.Thread(target=pump, daemon=True)
    t.start()
    rc = p.wait()
    t.join(10)
    if rc != 0:
        sys.exit(f"{variant}: armada run exited {rc}:\n" + "".join(lines)[-2000:])
    s = json.load(open(os.path.join(out, "summary.json")))
    dropped = sum(c["dropped"]["queue_full"] for c in s.get("live", {}).get("clients", []))
    for c in client:
        c.sock.close()
    return s["run"]["wall_seconds"] / s["run"]["steps"] * 1e6, dropped


variants = ["no-live", "live-no-client", "stuck-client"]
us = {v: [] for v in variants}
drops = []
for k in range(rounds):
    for v in variants:
        t, d = run(v, k)
        us[v].append(t)
        if v == "stuck-client":
            drops.append(d)
    print(f"round {k + 1}: " + ", ".join(f"{v} {us[v][-1]:.1f} us" for v in variants) + f"; stuck client dropped {drops[-1]}",
          flush=True)

base = statistics.median(us["no-live"])
print(f"\nExample 4.1, lockstep, --processes single, {duration:g} s simulated, {rounds} rounds, --live-rate {rate}; "
      "median step time and ratio to the run without --live:")
print("| variant | step [us] | ratio |\n|---|---|---|")
for v in variants:
    m = statistics.median(us[v])
    print(f"| {v} | {m:.1f} | {m / base:.3f} |")
print(f"stuck client: messages dropped (queue full) per run: {drops}")

#!/usr/bin/env python3
"""Step-time cost of DDS Security: Example 4.1 in lockstep with every service its own
process (`armada run`), unsecured and secured (`--secure`, files from
deploy/security/make-certs.sh: authentication, access control, every topic's data and
metadata encrypted), alternated ROUNDS times in the same invocation so both see the same
machine load. Prints each run's step and the ratio of the medians. Not a test.

usage: bench/dds_security.py [BUILD_BIN] [DURATION_S] [ROUNDS]
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile

bindir = sys.argv[1] if len(sys.argv) > 1 else "build/bin"
duration = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 3
src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
scenario = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
work = tempfile.mkdtemp(prefix="armada-bench-security-")
certs = os.path.join(work, "certs")
subprocess.run(["bash", os.path.join(src, "deploy/security/make-certs.sh"), certs, "--armada", os.path.join(bindir, "armada")], check=True, capture_output=True)


def step_us(secure, i):
    out = os.path.join(work, f"{'secured' if secure else 'plain'}-{i}")
    cmd = [os.path.join(bindir, "armada"), "run", scenario, "--out", out, "--duration", str(duration), "--no-progress",
           "--no-mcap", "--no-report"]
    if secure:
        cmd += ["--secure", certs]
    subprocess.run(cmd, check=True, capture_output=True)
    run = json.load(open(os.path.join(out, "summary.json")))["run"]
    return run["wall_seconds"] / run["steps"] * 1e6


plain, secured = [], []
for i in range(rounds):
    plain.append(step_us(False, i))
    secured.append(step_us(True, i))
    print(f"round {i + 1}: unsecured {plain[-1]:7.1f} us   secured {secured[-1]:7.1f} us", flush=True)
p, s = statistics.median(plain), statistics.median(secured)
print(f"Example 4.1 lockstep, {duration:g} s simulated, 11 processes on this host, {rounds} rounds alternated")
print(f"  median step unsecured: {p:7.1f} us")
print(f"  median step secured:   {s:7.1f} us")
print(f"  secured / unsecured:   {s / p:7.2f}")

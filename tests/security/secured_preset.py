#!/usr/bin/env python3
"""A preset under DDS Security with grants made from its service catalog
(`make-certs.sh --scenario`): the secured lockstep run completes, is exact and equals
`armada simulate` byte for byte. Every topic a service writes must be granted (the observer
preset's LeaderEstimate_i, the lossy preset's LinkFaultLog and LinkStats), or its writers
never match and the run stalls.

usage: secured_preset.py BIN_DIR SOURCE_DIR WORK_DIR SCENARIO [--duration S]
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import check, finish, simulate, skip  # noqa: E402

p = argparse.ArgumentParser()
p.add_argument("bindir")
p.add_argument("src")
p.add_argument("work")
p.add_argument("scenario")
p.add_argument("--duration", type=float, default=3.0)
args = p.parse_args()
armada = os.path.join(args.bindir, "armada")
scenario = os.path.join(args.src, args.scenario)


if not shutil.which("openssl"):
    skip("openssl is missing (bash deploy/install-test-deps.sh)")
shutil.rmtree(args.work, ignore_errors=True)
os.makedirs(args.work)
certs = os.path.join(args.work, "certs")
subprocess.run(["bash", os.path.join(args.src, "deploy/security/make-certs.sh"), certs, "--scenario", scenario, "--armada", armada],
               check=True)
catalog = json.loads(subprocess.run([armada, "catalog", scenario, "--json"], check=True, capture_output=True, text=True).stdout)
for s in catalog["services"]:
    grant = open(os.path.join(certs, s["name"], "permissions.xml")).read()
    check(all(f"<topic>{t}</topic>" in grant for t in s["outputs"]), f"{s['name']} may publish {s['outputs']}")

sim = os.path.join(args.work, "sim")
reference = simulate(armada, scenario, sim, args.duration)
out = os.path.join(args.work, "secured")
r = subprocess.run([armada, "run", scenario, "--out", out, "--duration", str(args.duration), "--no-progress", "--no-report",
                    "--mode", "lockstep", "--secure", certs], capture_output=True, text=True, timeout=600)
print(r.stdout[-1500:], r.stderr[-1500:])
check(r.returncode == 0, f"the secured run of {args.scenario} completes (exit {r.returncode})")
check("(a process each)" in r.stdout, "a secured run gives every service a process (and an identity) of its own")
summary = json.load(open(os.path.join(out, "summary.json")))
check(summary["run"].get("exact") is True, f"it is exact ({summary['run'].get('exactness', {}).get('reasons')})")
check(open(os.path.join(out, "trajectory.csv")).read() == reference,
      "the secured run equals simulate byte for byte")
finish()

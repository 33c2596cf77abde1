#!/usr/bin/env python3
"""`armada launch` without root: a manifest whose two hosts are both 127.0.0.1, each
launched as its own process tree on this machine (host one: leader, topology, logger,
plants and followers 1-2; host two: 3-4), with the run id derived from the manifest (no
--run-id) and the generated configuration. The logger's host writes the outputs and its
trajectory equals `armada simulate` byte for byte; the other host stops when the logger
announces the end. A launch with an unknown --host fails with the list of hosts.

usage: launch_localhost.py BIN_DIR SOURCE_DIR WORK_DIR [--duration S]
"""
import argparse
import os
import random
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import check, finish, simulate  # noqa: E402

p = argparse.ArgumentParser()
p.add_argument("bindir")
p.add_argument("src")
p.add_argument("work")
p.add_argument("--duration", type=float, default=3.0)
args = p.parse_args()
armada = os.path.join(args.bindir, "armada")


shutil.rmtree(args.work, ignore_errors=True)
os.makedirs(args.work)
paper = os.path.join(args.src, "deploy/scenarios/paper-example-4.1.yaml")
# A unique comment makes a unique text, hence derived run id and partition, so concurrent
# runs of this test never meet; the domain is fixed in a range the other tests do not use.
tag = random.SystemRandom().randrange(1, 2**40)
text = open(paper).read() + f"\n# launch_localhost {tag}\n"
scenario = os.path.join(args.work, "two-local-hosts.yaml")
open(scenario, "w").write(text + """
hosts:
  - {name: one, address: 127.0.0.1, services: [leader, topology, logger, plant-1, follower-1, plant-2, follower-2]}
  - {name: two, address: 127.0.0.1, services: [plant-3, follower-3, plant-4, follower-4]}
dds: {domain: 230}
""")
reference = simulate(armada, paper, os.path.join(args.work, "sim"), args.duration)

bad = subprocess.run([armada, "launch", scenario, "--host", "three", "--out", os.path.join(args.work, "bad")],
                     capture_output=True, text=True)
check(bad.returncode == 2 and "hosts: one, two" in bad.stderr, f"--host three is refused with the host list ({bad.stderr.strip()})")

procs = {}
for h in ("two", "one"):
    d = os.path.join(args.work, h)
    procs[h] = subprocess.Popen([armada, "launch", scenario, "--host", h, "--out", d, "--duration", str(args.duration),
                                 "--no-progress", "--no-mcap"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
outs = {}
for h, pr in procs.items():
    try:
        outs[h], _ = pr.communicate(timeout=240)
    except subprocess.TimeoutExpired:
        pr.kill()
        outs[h], _ = pr.communicate()
    print(f"--- host {h} (exit {pr.returncode}):\n{outs[h]}", end="", flush=True)
check(all(pr.returncode == 0 for pr in procs.values()), "both launches exit 0")
ids = {h: o.split("run id ")[1].split(",")[0] if "run id " in o else None for h, o in outs.items()}
check(ids["one"] is not None and ids["one"] == ids["two"], f"both hosts derive the same run id ({ids})")
check("logger announced the end" in outs["two"], "host two stops when the logger announces the end of the run")
traj = os.path.join(args.work, "one", "trajectory.csv")
check(os.path.exists(traj) and open(traj).read() == reference, "host one's trajectory.csv equals armada simulate byte for byte")
check(not os.path.exists(os.path.join(args.work, "two", "trajectory.csv")), "host two writes no outputs of the logger")
check(sorted(os.listdir(os.path.join(args.work, "two", "logs"))) ==
      ["follower-3.log", "follower-4.log", "plant-3.log", "plant-4.log"], "host two ran exactly its four services")
finish()

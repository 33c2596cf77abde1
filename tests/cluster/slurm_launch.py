#!/usr/bin/env python3
"""cluster.slurm_launch: a multi-host run as Slurm tasks (tests/support/slurm_cluster.py: a
real slurmctld and two slurmd on this machine). `srun --nodes=2 --ntasks=2 armada launch
SCENARIO --host-from-env --out DIR` starts both hosts of a manifest on 127.0.0.1 (task 0:
leader, topology, logger, followers 1-2; task 1: followers 3-4): both derive one run id,
the logger's host writes DIR/trajectory.csv, byte-identical to `armada simulate`, the other
its logs into DIR/hosts/two. deploy/slurm/run.sbatch does the same as a batch job. A task
count that differs from the manifest's hosts is refused.

usage: slurm_launch.py BIN_DIR SOURCE_DIR WORK_DIR [--duration S]
"""
import argparse
import os
import random
import shutil
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import check, finish, quoted, read, simulate  # noqa: E402
from slurm_cluster import slurm  # noqa: E402

p = argparse.ArgumentParser()
p.add_argument("bindir")
p.add_argument("src")
p.add_argument("work")
p.add_argument("--duration", type=float, default=2.0)
args = p.parse_args()
armada = os.path.join(args.bindir, "armada")
work = os.path.abspath(args.work)
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
paper = os.path.join(args.src, "deploy/scenarios/paper-example-4.1.yaml")
# A unique comment: a unique derived run id and partition (concurrent runs never meet); a
# domain of its own (launch_localhost has 230).
tag = random.SystemRandom().randrange(1, 2**40)
scenario = os.path.join(work, "two-slurm-hosts.yaml")
open(scenario, "w").write(read(paper) + f"\n# slurm_launch {tag}\n" + """
hosts:
  - {name: one, address: 127.0.0.1, services: [leader, topology, logger, plant-1, follower-1, plant-2, follower-2]}
  - {name: two, address: 127.0.0.1, services: [plant-3, follower-3, plant-4, follower-4]}
dds: {domain: 229}
""")
reference = simulate(armada, paper, os.path.join(work, "sim"), args.duration)
launch = ["--duration", str(args.duration), "--no-progress", "--no-mcap"]

with slurm(work) as s:
    out = os.path.join(work, "srun")
    t0 = time.time()
    r = subprocess.run(["srun", "--nodes=2", "--ntasks=2", "--ntasks-per-node=1", "--kill-on-bad-exit=1", "--label", armada, "launch",
                        scenario, "--host-from-env", "--out", out, *launch], capture_output=True, text=True, env=s.env(), timeout=300)
    print(f"srun ended in {time.time() - t0:.1f} s (exit {r.returncode}):\n{quoted(r.stdout + r.stderr)}", flush=True)
    check(r.returncode == 0, "srun --ntasks=2 armada launch --host-from-env exits 0")
    ids = {line.split(":")[0].strip(): line.split("run id ")[1].split(",")[0] for line in r.stdout.splitlines() if "run id " in line}
    check(len(ids) == 2 and len(set(ids.values())) == 1, f"both tasks derive the same run id ({ids})")
    check("host one (127.0.0.1)" in r.stdout and "host two (127.0.0.1)" in r.stdout, "task 0 runs host one, task 1 host two")
    traj = os.path.join(out, "trajectory.csv")
    check(os.path.exists(traj) and read(traj) == reference, "the logger's host's trajectory.csv equals armada simulate byte for byte")
    check(sorted(os.listdir(os.path.join(out, "hosts", "two", "logs"))) == ["follower-3.log", "follower-4.log", "plant-3.log", "plant-4.log"],
          "host two ran exactly its four services, its logs in DIR/hosts/two")

    # The batch script: the same run as one sbatch.
    out_b = os.path.join(work, "sbatch")
    job = s.sbatch("--nodes=2", "--ntasks=2", "--ntasks-per-node=1", f"--output={work}/slurm-run-%j.out",
                   os.path.join(args.src, "deploy/slurm/run.sbatch"), scenario, out_b, *launch, env={"ARMADA": armada})
    state = s.wait(job, 300)
    check(list(state.values()) == ["COMPLETED"], f"sbatch deploy/slurm/run.sbatch completes: {state}")
    traj = os.path.join(out_b, "trajectory.csv")
    check(os.path.exists(traj) and read(traj) == reference, "run.sbatch's trajectory.csv equals armada simulate byte for byte")

    # One task for two hosts: refused, naming the count.
    r = subprocess.run(["srun", "--ntasks=1", armada, "launch", scenario, "--host-from-env", "--out", os.path.join(work, "three"), *launch],
                       capture_output=True, text=True, env=s.env(), timeout=120)
    check(r.returncode != 0 and "SLURM_NTASKS=1, but" in r.stderr and "run srun --ntasks=2" in r.stderr,
          f"srun --ntasks=1 is refused: {r.stderr.strip()}")
r = subprocess.run([armada, "launch", scenario, "--host-from-env", "--out", os.path.join(work, "no-slurm")], capture_output=True, text=True,
                   env={k: v for k, v in os.environ.items() if not k.startswith("SLURM")})
check(r.returncode == 2 and "SLURM_NTASKS is not set" in r.stderr, f"outside Slurm --host-from-env is refused: {r.stderr.strip()}")
r = subprocess.run([armada, "launch", scenario, "--host-from-env", "--host", "one", "--out", os.path.join(work, "both")], capture_output=True,
                   text=True)
check(r.returncode == 2 and "excludes" in r.stderr, f"--host and --host-from-env exclude each other: {r.stderr.strip()}")
finish()

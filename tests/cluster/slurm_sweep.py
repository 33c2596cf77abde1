#!/usr/bin/env python3
"""cluster.slurm_sweep: deploy/slurm/sweep.sbatch on a real Slurm (tests/support/slurm_cluster.py:
munged, slurmctld and two slurmd on this machine). A 4-task array job runs the four shards
of a 2 x 2 grid, a job depending on it (afterok) merges them: sweep.csv and sweep.html equal
the unsharded `armada sweep` byte for byte. An array whose tasks fail leaves its merge job
never started (DependencyNeverSatisfied; the harness scancels it).

usage: slurm_sweep.py BIN_DIR SOURCE_DIR WORK_DIR
"""
import os
import shutil
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import check, die, finish, read, run, tail  # noqa: E402
from slurm_cluster import slurm  # noqa: E402

bindir, src, work = sys.argv[1:4]
work = os.path.abspath(work)
armada = os.path.join(bindir, "armada")
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
paper = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
script = os.path.join(src, "deploy/slurm/sweep.sbatch")
grid = ["--delay", "0,0.02", "--loss", "0,0.2", "--duration", "1"]

ref_dir = os.path.join(work, "unsharded")
r = run(armada, "sweep", paper, *grid, "--out", ref_dir)
if r.returncode != 0:
    die(f"the unsharded armada sweep exits {r.returncode}: {tail(r.stderr)}")

with slurm(work) as s:
    env = {"ARMADA": armada}
    out = os.path.join(work, "sweep")
    t0 = time.time()
    array = s.sbatch("--array=0-3", f"--output={work}/slurm-%A_%a.out", script, paper, out, *grid, env=env)
    merge = s.sbatch(f"--dependency=afterok:{array}", f"--output={work}/slurm-merge-%j.out", script, "merge", out, env=env)
    tasks, merged = s.wait(array, 600), s.wait(merge, 600)
    print(f"array and merge ended in {time.time() - t0:.1f} s", flush=True)
    check(sorted(tasks) == ["0", "1", "2", "3"] and set(tasks.values()) == {"COMPLETED"}, f"the 4 array tasks complete: {tasks}")
    check(list(merged.values()) == ["COMPLETED"], f"the afterok merge job completes: {merged}")
    check(sorted(os.listdir(os.path.join(out, "shards"))) == [f"sweep-shard-{i}-of-4.json" for i in range(4)],
          "each task wrote its shard file into OUT/shards")
    for f in ("sweep.csv", "sweep.html"):
        p = os.path.join(out, f)
        check(os.path.exists(p) and read(p) == read(os.path.join(ref_dir, f)), f"the merged {f} equals the unsharded sweep's byte for byte")
    if not os.path.exists(os.path.join(out, "sweep.csv")):
        for f in sorted(os.listdir(work)):
            if f.startswith("slurm-"):
                print(f"--- {f}:\n{tail(read(os.path.join(work, f)))}")

    # Tasks that fail (a grid armada refuses): the merge never runs, and is cancelled.
    bad = os.path.join(work, "bad")
    array = s.sbatch("--array=0-1", f"--output={work}/bad-%A_%a.out", script, paper, bad, "--delay", "x", "--loss", "0", env=env)
    merge = s.sbatch(f"--dependency=afterok:{array}", f"--output={work}/bad-merge-%j.out", script, "merge", bad, env=env)
    tasks, merged = s.wait(array, 300), s.wait(merge, 300)
    check(set(tasks.values()) == {"FAILED"}, f"array tasks with a bad grid fail: {tasks}")
    check(list(merged.values()) == ["DependencyNeverSatisfied"] and not os.path.exists(os.path.join(bad, "sweep.csv")),
          f"their merge job never runs (then scancel'ed): {merged}")
finish()

#!/usr/bin/env python3
"""faults.sweep_shards: `armada sweep --shard I/N` runs only its share of the cells and writes a
shard file; `armada sweep merge` gives the unsharded sweep.csv and sweep.html byte for byte,
whatever the order or folders the shards come in, and refuses (exit 2, naming the files and
the field) shards of another grid or scenario, a missing shard, a shard given twice and a
malformed shard file. Shards over DDS (--dds) merge to the in-process table.

usage: sweep_shards.py BIN_DIR SOURCE_DIR WORK_DIR
"""
import json
import os
import shutil
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import check, die, finish, read, run, tail  # noqa: E402

bindir, src, work = sys.argv[1:4]
armada = os.path.join(bindir, "armada")
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
paper = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
grid = ["--delay", "0,0.02", "--loss", "0,0.2", "--duration", "1"]


def sweep(out, *extra):
    r = run(armada, "sweep", paper, *grid, "--out", out, *extra)
    if r.returncode != 0:
        die(f"armada sweep {' '.join(extra)} exits {r.returncode}: {tail(r.stderr)}")
    return r


def merge(out, *shards):
    return run(armada, "sweep", "merge", out, *shards, "--force")


sweep(os.path.join(work, "unsharded"))
# Three shards of four cells (2, 1, 1), each in its own folder as array tasks on other machines write them.
shard_dirs = [os.path.join(work, f"shard-{i}") for i in range(3)]
for i, d in enumerate(shard_dirs):
    r = sweep(d, "--shard", f"{i}/3")
    check(f": {2 if i == 0 else 1} of 4 cells)" in r.stdout and os.listdir(d) == [f"sweep-shard-{i}-of-3.json"],
          f"shard {i}/3 runs its share and writes only its shard file ({r.stdout.strip().splitlines()[-1]})")
ref = {f: read(os.path.join(work, "unsharded", f)) for f in ("sweep.csv", "sweep.html")}
r = merge(os.path.join(work, "merged"), *reversed(shard_dirs))
check(r.returncode == 0, f"sweep merge exits 0: {tail(r.stderr)}")
for f, text in ref.items():
    check(read(os.path.join(work, "merged", f)) == text, f"the merged {f} equals the unsharded sweep's byte for byte")
check(sorted(os.listdir(os.path.join(work, "merged"))) == ["sweep.csv", "sweep.html"], "the merge writes exactly sweep.csv and sweep.html")

# Shards sharing one folder (one --out for every task) merge alike.
shared = os.path.join(work, "shared")
for i in range(2):
    sweep(shared, "--shard", f"{i}/2")
r = merge(os.path.join(work, "merged-shared"), shared)
check(r.returncode == 0 and read(os.path.join(work, "merged-shared", "sweep.csv")) == ref["sweep.csv"],
      f"two shards in one folder merge to the unsharded sweep.csv: {tail(r.stderr)}")

# Over DDS (--dds, each cell an armada run in lockstep): two shards in one folder, each cell's
# run folder under cells/; the merged table equals the in-process one (sweep.html says how it ran).
dds = os.path.join(work, "dds")
for i in range(2):
    sweep(dds, "--dds", "--shard", f"{i}/2")
r = merge(os.path.join(work, "merged-dds"), dds)
check(r.returncode == 0 and read(os.path.join(work, "merged-dds", "sweep.csv")) == ref["sweep.csv"],
      f"two shards over DDS merge to the in-process sweep.csv byte for byte: {tail(r.stderr)}")
check("over DDS (lockstep)" in read(os.path.join(work, "merged-dds", "sweep.html")) and len(os.listdir(os.path.join(dds, "cells"))) == 4,
      "the merged sweep.html says the cells ran over DDS; each cell kept its run folder")


def refused(what, args, *parts):
    r = merge(os.path.join(work, "refused"), *args)
    check(r.returncode == 2 and all(p in r.stderr for p in parts), f"{what} is refused (exit {r.returncode}): {r.stderr.strip()}")


refused("a missing shard", [shard_dirs[0], shard_dirs[2]], "missing shards: 1/3")
refused("a shard given twice", [*shard_dirs, os.path.join(shard_dirs[1], "sweep-shard-1-of-3.json")],
        "shard 1/3 is given twice", shard_dirs[1])
refused("shards of two shard counts", [shard_dirs[0], shared], "shard count N differs", shard_dirs[0], shared)
other_grid = os.path.join(work, "other-grid")
run(armada, "sweep", paper, "--delay", "0,0.02", "--loss", "0,0.3", "--duration", "1", "--out", other_grid, "--shard", "1/3")
refused("a shard of another grid", [shard_dirs[0], other_grid, shard_dirs[2]], "grid (--loss) differs", other_grid)
other_sc = os.path.join(work, "other-scenario")
sweep(other_sc, "--shard", "2/3", "--set", "seed=3")
refused("a shard of another scenario (--set)", [shard_dirs[0], shard_dirs[1], other_sc], "scenario (its text after --set) differs", other_sc)
bad = os.path.join(work, "malformed")
os.makedirs(bad)
doc = json.load(open(os.path.join(shard_dirs[1], "sweep-shard-1-of-3.json")))
del doc["cells"][0]["samples_sent"]
json.dump(doc, open(os.path.join(bad, "sweep-shard-1-of-3.json"), "w"))
refused("a malformed shard file", [shard_dirs[0], bad, shard_dirs[2]], os.path.join(bad, "sweep-shard-1-of-3.json"), "cell 1: field 'samples_sent' is missing")
open(os.path.join(bad, "sweep-shard-1-of-3.json"), "w").write('{"armada_sweep_shard": 1')
refused("a truncated shard file", [shard_dirs[0], bad, shard_dirs[2]], "not JSON")
check(not os.path.exists(os.path.join(work, "refused", "sweep.csv")), "a refused merge writes nothing")
r = run(armada, "sweep", paper, *grid, "--out", os.path.join(work, "bad-shard"), "--shard", "3/3")
check(r.returncode == 2 and "0 <= I < N" in r.stderr, f"--shard 3/3 is refused: {r.stderr.strip()}")
finish()

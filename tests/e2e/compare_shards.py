#!/usr/bin/env python3
"""e2e.compare_shards: `armada compare --shard I/N --out DIR` runs only its share of the runs
(scenario, variant, seed) and writes a shard file; `armada compare merge` prints the table
of the unsharded compare byte for byte, with and without variants, and refuses (exit 2,
naming the files and the field) a missing shard, a shard given twice and shards of other
seeds or variants.

usage: compare_shards.py BIN_DIR SOURCE_DIR WORK_DIR
"""
import os
import shutil
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import check, die, finish, run, tail  # noqa: E402

bindir, src, work = sys.argv[1:4]
armada = os.path.join(bindir, "armada")
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
paper = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
short = ["--set", "time.duration=1", "--jobs", "2"]


def compare(*args):
    r = run(armada, "compare", paper, *short, *args)
    if r.returncode != 0:
        die(f"armada compare {' '.join(args)} exits {r.returncode}: {tail(r.stderr)}")
    return r.stdout


for name, study in (("plain", ["--seeds", "1-4"]), ("variants", ["--seeds", "1-3", "--variant", "gamma 8.5: follower_defaults.controller.gamma=8.5",
                                                                  "--variant", "gamma 4: follower_defaults.controller.gamma=4"])):
    ref = compare(*study)
    n = 4 if name == "plain" else 5
    dirs = [os.path.join(work, name, f"shard-{i}") for i in range(n)]
    for i, d in enumerate(dirs):
        out = compare(*study, "--shard", f"{i}/{n}", "--out", d)
        check(os.listdir(d) == [f"compare-shard-{i}-of-{n}.json"] and "| follower |" not in out,
              f"{name}: shard {i}/{n} writes its shard file, no table ({out.strip()})")
    r = run(armada, "compare", "merge", *reversed(dirs))
    check(r.returncode == 0 and r.stdout == ref, f"{name}: compare merge prints the unsharded table byte for byte: {tail(r.stderr)}")
    if r.stdout != ref:
        print(ref, r.stdout, sep="\n---\n")


def refused(what, args, *parts):
    r = run(armada, "compare", "merge", *args)
    check(r.returncode == 2 and all(p in r.stderr for p in parts) and r.stdout == "", f"{what} is refused (exit {r.returncode}): {r.stderr.strip()}")


plain = [os.path.join(work, "plain", f"shard-{i}") for i in range(4)]
refused("a missing shard", plain[:3], "missing shards: 3/4")
refused("a shard given twice", [*plain, plain[2]], "shard 2/4 is given twice")
other = os.path.join(work, "other-seeds")
compare("--seeds", "2-5", "--shard", "1/4", "--out", other)
refused("a shard of other seeds", [plain[0], other, *plain[2:]], "seeds (--seeds) differs", other)
variants = [os.path.join(work, "variants", f"shard-{i}") for i in range(5)]
refused("shards of a compare with variants and one without", [*plain, *variants], "differs")
r = run(armada, "compare", paper, "--out", os.path.join(work, "no-shard"))
check(r.returncode == 2 and "give --shard I/N too" in r.stderr, f"--out without --shard is refused: {r.stderr.strip()}")
finish()

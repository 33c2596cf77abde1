#!/usr/bin/env python3
"""e2e.force: every command that writes an output folder treats an earlier run's outputs
alike (libs/output/include/armada/out_dir.hpp): `simulate --out`, `sweep --out` and
`export --csv` into a folder that holds their outputs exit 2, name the files and --force,
and change nothing; with --force they replace exactly their outputs and leave every other
file of the folder alone (an export keeps a CSV that is not one of its own). `armada run
--force` is checked by the e2e.dds tests, which rerun into their folders.

usage: force.py BIN_DIR SOURCE_DIR WORK_DIR
"""
import os
import shutil
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402
from harness import check, finish, read, write  # noqa: E402

bindir, src, work = sys.argv[1:4]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
armada = os.path.join(bindir, "armada")
good = os.path.join(src, "tests/scenarios/good-minimal.yaml")


def twice(name, args, outputs, folder, flag="--out"):
    """Runs `args` into a fresh `folder`, again without --force (refused, nothing changed),
    then with --force (replaced, a file of the user's kept)."""
    r = harness.run(armada, *args, timeout=300)
    check(r.returncode == 0, f"{name} into a fresh folder exits 0 ({r.stderr.strip()[-200:]})")
    mine = os.path.join(folder, "notes.txt")
    write(mine, "the user's own file\n")
    before = {o: read(os.path.join(folder, o)) for o in outputs if os.path.isfile(os.path.join(folder, o))}
    for o in before:  # marks that only a rewrite removes
        write(os.path.join(folder, o), before[o] + "MARK\n")
    r = harness.run(armada, *args, timeout=300)
    said = r.stderr.strip()
    check(r.returncode == 2 and "holds the outputs of an earlier run" in said and "--force" in said and flag in said
          and all(o in said for o in outputs),
          f"{name} again without --force exits 2 naming {', '.join(outputs)} and --force (exit {r.returncode}: {said[-300:]})")
    check(all(read(os.path.join(folder, o)).endswith("MARK\n") for o in before), f"{name}: the refused run changed nothing")
    r = harness.run(armada, *args, "--force", timeout=300)
    check(r.returncode == 0, f"{name} --force exits 0 ({r.stderr.strip()[-200:]})")
    check(all(not read(os.path.join(folder, o)).endswith("MARK\n") for o in before), f"{name} --force rewrote {', '.join(before)}")
    check(read(mine) == "the user's own file\n", f"{name} --force left the user's notes.txt alone")


sim = os.path.join(work, "sim")
twice("simulate", ["simulate", good, "--out", sim], ["summary.json", "trajectory.csv"], sim)
sweep = os.path.join(work, "sweep")
twice("sweep", ["sweep", good, "--delay", "0", "--loss", "0", "--out", sweep], ["sweep.csv", "sweep.html"], sweep)

# export needs a recording: one lockstep run over DDS of the minimal scenario.
run = os.path.join(work, "run")
r = harness.run(armada, "run", good, "--out", run, "--no-progress", "--no-report", "--force", timeout=300)
check(r.returncode == 0, f"armada run records run.mcap ({r.stderr.strip()[-200:]})")
csv = os.path.join(work, "csv")
os.makedirs(csv)
write(os.path.join(csv, "mine.csv"), "a,b\n1,2\n")  # a CSV of the user's, not an export's
twice("export", ["export", os.path.join(run, "run.mcap"), "--csv", csv], ["JointState_1.csv", "ServiceEvent.csv"], csv, flag="--csv")
check(read(os.path.join(csv, "mine.csv")) == "a,b\n1,2\n", "export --force left a CSV that is not its own alone")
finish()

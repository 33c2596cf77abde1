#!/usr/bin/env python3
"""e2e.exit_codes: the exit status table (libs/core/include/armada/exit_status.hpp,
docs/architecture.md) holds for every executable: 2 for every command-line error (CLI11's
own codes, e.g. 109 for an unknown flag, never leak), 2 for bad input, 1 for a command that
could not do its work, 0 after --help, whose epilogue lists the table. The codes of runs
(3 not exact, 4 incomplete, 5 diverged, 128 + N) are checked where such runs happen:
e2e.simulate_outputs (5), e2e.dds.diverged (5 over DDS, both layouts), e2e.dds.forged, e2e.dds.bad_samples (3), unit Host.AStoppedRunReturnsTheSignalOrIncomplete (4, 128 + N),
e2e.signals and e2e.dds.killed_service (128 + N), faults.full_disk and
e2e.record.killed_logger (1).

usage: exit_codes.py BIN_DIR SOURCE_DIR WORK_DIR
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402
from harness import check, finish  # noqa: E402

bindir, src, work = sys.argv[1:4]
os.makedirs(work, exist_ok=True)
armada = os.path.join(bindir, "armada")
good = os.path.join(src, "tests/scenarios/good-minimal.yaml")
services = ["armada-leader", "armada-topology", "armada-plant", "armada-follower", "armada-logger", "armada-host"]


def expect(want, args, why, exe=armada, needle=None):
    r = harness.run(exe, *args, timeout=120)
    said = (r.stdout + r.stderr).strip()
    ok = r.returncode == want and (needle is None or needle in said)
    check(ok, f"{why}: {os.path.basename(exe)} {' '.join(map(str, args))} exits {r.returncode} (want {want})"
          + ("" if ok else f": {said[-300:]}"))
    return r


table = "Exit status: 0 ok"
expect(0, ["--help"], "help", needle=table)
expect(2, [], "no command", needle="subcommand")
expect(2, ["frobnicate"], "an unknown command")
expect(2, ["run", good, "--no-such-flag"], "an unknown flag of run")
expect(2, ["simulate", good, "--duration", "abc"], "a value that is not a number")
expect(2, ["simulate", good, "--bogus"], "an unknown flag of simulate")
expect(2, ["validate", os.path.join(work, "missing.yaml")], "a scenario that does not exist")
bad = os.path.join(work, "bad.yaml")
harness.write(bad, "followers: [\n")
expect(2, ["validate", bad], "a scenario that is not YAML", needle=bad)
expect(2, ["export", os.path.join(work, "missing.mcap"), "--csv", os.path.join(work, "csv")], "a recording that does not exist")
expect(2, ["compare", good, "--seeds", "x"], "a bad --seeds", needle="--seeds")
junk = os.path.join(work, "junk.mcap")
with open(junk, "wb") as fh:
    fh.write(b"not a recording at all" * 10)
expect(1, ["export", junk, "--csv", os.path.join(work, "csv")], "a recording that cannot be read", needle="junk.mcap")
expect(0, ["validate", good], "a good scenario")
for exe in services:
    path = os.path.join(bindir, exe)
    expect(0, ["--help"], "help", exe=path, needle=table)
    expect(2, ["--no-such-flag"], "an unknown flag", exe=path)
expect(2, ["--scenario", os.path.join(work, "missing.yaml"), "--id", "1"], "a service given a missing scenario",
       exe=os.path.join(bindir, "armada-plant"), needle="missing.yaml")
expect(2, ["--scenario", good, "--services", "plant-9"], "a host given a service the scenario has not",
       exe=os.path.join(bindir, "armada-host"), needle="plant-9")
finish()

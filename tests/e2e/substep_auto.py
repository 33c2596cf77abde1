#!/usr/bin/env python3
"""e2e.substep_auto: `time.substep: auto` is chosen once, recorded in summary.json
(scenario.substep and scenario.substep_auto) and reproducible: the recorded sub-step given
explicitly writes the same trajectory.csv, and a lockstep run over DDS (every service
choosing for itself) is byte-identical to simulate. A tolerance no sub-step meets is refused
naming it, and time.tolerance without auto is refused (issue #28).

usage: substep_auto.py BIN_DIR SOURCE_DIR WORK_DIR
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402
from harness import check, finish  # noqa: E402

bindir, src, work = sys.argv[1:4]
armada = os.path.join(bindir, "armada")
paper = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
auto = ["--set", "time.substep=auto"]

csv_auto = harness.simulate(armada, paper, os.path.join(work, "auto"), duration="3", extra=auto)
s = harness.load_json(os.path.join(work, "auto", "summary.json"))["scenario"]
a = s.get("substep_auto")
check(a is not None and a["tolerance"] == 1e-9 and a["horizon"] > 0, f"summary.json records scenario.substep_auto: {a}")
check(a is not None and 0 <= a["estimate"] <= a["tolerance"], f"the chosen sub-step's estimate is within the tolerance: {a}")
chosen = s["substep"]
check(0 < chosen <= s["step"] and round(s["step"] / chosen) * chosen == s["step"], f"the chosen sub-step {chosen} divides the step")

again = harness.simulate(armada, paper, os.path.join(work, "explicit"), duration="3", extra=["--set", f"time.substep={chosen!r}"])
check(again == csv_auto, f"the recorded sub-step ({chosen!r} s) given explicitly writes the same trajectory.csv")

v = harness.run(armada, "validate", paper, *auto)
check(v.returncode == 0 and f"RK4 sub-step {chosen:g} s (auto" in v.stdout, "validate prints the choice: " + v.stdout[-400:])

dds = os.path.join(work, "dds")
r = harness.run(armada, "run", paper, "--out", dds, "--no-progress", "--force", "--no-report", "--duration", "3", *auto)
check(r.returncode == 0, f"armada run with auto exits 0 (got {r.returncode}): {r.stderr[-400:]}")
if r.returncode == 0:
    check(harness.read(os.path.join(dds, "trajectory.csv")) == csv_auto,
          "the lockstep run over DDS (each service choosing) is byte-identical to simulate")
    check(harness.load_json(os.path.join(dds, "summary.json"))["scenario"]["substep"] == chosen, "it records the same sub-step")

tight = harness.run(armada, "simulate", paper, "--out", os.path.join(work, "tight"), *auto, "--set", "time.tolerance=1e-15")
check(tight.returncode == 2 and "time.tolerance 1e-15" in tight.stderr and "time.substep: auto" in tight.stderr,
      f"a tolerance no sub-step meets is refused naming it (exit {tight.returncode}): {tight.stderr.strip()[-300:]}")
check(not os.path.exists(os.path.join(work, "tight", "summary.json")), "the refused run wrote nothing")
alone = harness.run(armada, "validate", paper, "--set", "time.tolerance=1e-7")
check(alone.returncode == 2 and "applies only with time.substep: auto" in alone.stderr,
      f"time.tolerance without auto is refused (exit {alone.returncode}): {alone.stderr.strip()[-200:]}")
finish()

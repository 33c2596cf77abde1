#!/usr/bin/env python3
"""e2e.laws.compare_variants: `armada compare --variant` (any --jobs) makes a column per variant whose cells are
what the same scenario, written out as a file, gives without variants (the recommended preset with
composite adaptation put in by --variant equals deploy/scenarios/paper-example-4.1-composite.yaml;
--set applies to every column), and a bad variant is refused before anything runs, naming it.

usage: compare_variants.py BIN_DIR SOURCE_DIR WORK_DIR
"""
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402
from harness import check, finish  # noqa: E402

bindir, src, work = sys.argv[1:4]
armada = os.path.join(bindir, "armada")
scen = os.path.join(src, "deploy/scenarios")
rec, comp = os.path.join(scen, "paper-example-4.1-recommended.yaml"), os.path.join(scen, "paper-example-4.1-composite.yaml")
common = ["--seeds", "2-3", "--set", "time.duration=12"]
composite = "composite: follower_defaults.controller.law=composite;follower_defaults.controller.composite={gain: 1200, filter: 40}"
v = harness.run(armada, "compare", rec, *common, "--variant", "paper: follower_defaults.controller.law=paper", "--variant", composite,
                "--jobs", "2")
check(v.returncode == 0, "compare with two variants exits 0: " + v.stderr[-300:])
v1 = harness.run(armada, "compare", rec, *common, "--variant", "paper: follower_defaults.controller.law=paper", "--variant", composite,
                 "--jobs", "1")
check(v1.returncode == 0 and v1.stdout == v.stdout, "the table is the same with --jobs 1 and --jobs 2")
check("| scenario | follower | paper | composite |" in v.stdout, "the columns are headed by the variants' labels:\n" + v.stdout[:300])
cells = {}
for m in re.finditer(r"^\| paper-example-4\.1-recommended \| (\d) \| ([^|]+) \| ([^|]+) \|$", v.stdout, re.M):
    cells[int(m.group(1))] = (m.group(2).strip(), m.group(3).strip())
check(sorted(cells) == [1, 2, 3, 4], f"a row per follower ({sorted(cells)})")
plain = harness.run(armada, "compare", rec, comp, *common)
check(plain.returncode == 0, "compare of the two files exits 0: " + plain.stderr[-300:])
rows = {}
for m in re.finditer(r"^\| (paper-example-4\.1-\w+) \| (\d) \| ([0-9.e-]+) \| ([0-9.e-]+) \| (\d+)/(\d+) \|$", plain.stdout, re.M):
    rows[(m.group(1), int(m.group(2)))] = f"{m.group(3)} / {m.group(4)}, {m.group(5)}/{m.group(6)} diverged"
for i in sorted(cells):
    check(cells[i][0] == rows.get(("paper-example-4.1-recommended", i)),
          f"follower {i}: the paper column {cells[i][0]!r} is the preset's {rows.get(('paper-example-4.1-recommended', i))!r}")
    check(cells[i][1] == rows.get(("paper-example-4.1-composite", i)),
          f"follower {i}: the composite column {cells[i][1]!r} is the composite file's {rows.get(('paper-example-4.1-composite', i))!r}")
bad = harness.run(armada, "compare", rec, *common, "--variant", composite, "--variant", "pd: follower_defaults.controller.law=pdd")
check(bad.returncode == 2, f"a bad last variant is refused with exit 2 (got {bad.returncode})")
check("--set follower_defaults.controller.law=pdd: followers[0].controller.law: must be one of" in bad.stderr,
      "... naming it: " + bad.stderr.strip()[-300:])
check(bad.stdout == "", "... before any table is printed: " + bad.stdout[:200])
finish()

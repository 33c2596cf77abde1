#!/usr/bin/env python3
"""e2e.laws.composite_target: composite adaptation reaches its target on a few seeds
(issue #22; the 20-seed table is in docs/laws.md): on
deploy/scenarios/paper-example-4.1-composite.yaml (unknown Theta) the median RMS |e| over the
last 10 s is below 1e-3 m for every follower with no divergence, and below the paper's
gradient law on the recommended preset, the same seeds, the same robots.

usage: composite_target.py BIN_DIR SOURCE_DIR WORK_DIR
"""
import os
import re
import shutil
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402
from harness import check, finish  # noqa: E402

bindir, src, work = sys.argv[1:4]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
armada = os.path.join(bindir, "armada")
scen = os.path.join(src, "deploy/scenarios")
r = harness.run(armada, "compare", os.path.join(scen, "paper-example-4.1-recommended.yaml"),
                os.path.join(scen, "paper-example-4.1-composite.yaml"), "--seeds", "2-4", timeout=600)
check(r.returncode == 0, "compare exits 0: " + r.stderr[-300:])
rows = {}
for m in re.finditer(r"^\| (paper-example-4\.1-\w+) \| (\d) \| ([0-9.e-]+) \| ([0-9.e-]+) \| (\d+)/(\d+) \|$", r.stdout, re.M):
    rows[(m.group(1), int(m.group(2)))] = (float(m.group(3)), int(m.group(5)))
check(len(rows) == 8, f"a row per scenario and follower ({len(rows)} found):\n{r.stdout[-800:]}")
for i in range(1, 5):
    comp, grad = rows.get(("paper-example-4.1-composite", i)), rows.get(("paper-example-4.1-recommended", i))
    if not comp or not grad:
        continue
    check(comp[1] == 0, f"follower {i}: no composite run diverges")
    check(comp[0] < 1e-3, f"follower {i}: composite median RMS {comp[0]} m < 1e-3 m")
    check(comp[0] < grad[0], f"follower {i}: composite {comp[0]} m below the gradient law's {grad[0]} m")
finish()

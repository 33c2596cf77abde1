#!/usr/bin/env python3
"""faults.sweep_dds: `armada sweep --dds` runs every cell over DDS (lockstep); its table equals the
in-process sweep's byte for byte.

usage: sweep_dds.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import csv
import json
import os
import subprocess

from dds_common import armada, work, paper, check, finish
from harness import scenario_followers

delays, losses = ["0", "0.02"], ["0", "0.2"]
grid = ["--delay", ",".join(delays), "--loss", ",".join(losses), "--duration", "2"]
cells, followers = len(delays) * len(losses), scenario_followers(armada, paper)
outs = {}
for name, extra in (("dds", ["--dds"]), ("inproc", [])):
    outs[name] = os.path.join(work, "sweep-" + name)
    r = subprocess.run([armada, "sweep", "--force", paper, *grid, "--out", outs[name], *extra], capture_output=True, text=True, timeout=600)
    check(r.returncode == 0, f"armada sweep {' '.join(extra)} exits 0: " + r.stderr[-300:])
a, b = (open(os.path.join(outs[n], "sweep.csv")).read() for n in ("dds", "inproc"))
check(a == b and a.count("\n") == 1 + cells * followers,
      f"the sweep over DDS equals the in-process sweep byte for byte ({cells} cells x {followers} followers)")
if a != b:  # say which cells differ and what their runs reported
    for cell in sorted(os.listdir(os.path.join(outs["dds"], "cells"))):
        sm = json.load(open(os.path.join(outs["dds"], "cells", cell, "summary.json")))
        print(cell, [f["rms_e_last10"] for f in sm["followers"]], sm.get("incidents"), sm["run"])
check(all(os.path.exists(os.path.join(outs["dds"], "cells", f"delay-{d}-loss-{l}", "summary.json")) for d in delays for l in losses),
      "each DDS cell keeps its run folder")

# The same grid on the plant links (every joint-state and torque link): over DDS it equals
# the in-process sweep, and the swept links' counts are the plant links'.
plant = {}
for name, extra in (("dds", ["--dds"]), ("inproc", [])):
    plant[name] = os.path.join(work, "sweep-plant-" + name)
    r = subprocess.run([armada, "sweep", "--force", paper, *grid, "--links", "plant", "--out", plant[name], *extra], capture_output=True, text=True,
                       timeout=600)
    check(r.returncode == 0, f"armada sweep --links plant {' '.join(extra)} exits 0: " + r.stderr[-300:])
a, b = (open(os.path.join(plant[n], "sweep.csv")).read() for n in ("dds", "inproc"))
check(a == b and a.count("\n") == 1 + cells * followers, "the plant-link sweep over DDS equals the in-process one byte for byte")
rows = list(csv.DictReader(a.splitlines()))
steps = round(2 / 0.001)
check(all(r["links"] == "plant" for r in rows), "sweep.csv names the swept links")
full = followers * (2 * steps + 1)  # every joint state (steps 0..K) and torque (0..K-1) of every robot
by_cell = {}
for r in rows:
    by_cell.setdefault((r["delay_s"], r["loss"]), []).append(r)
clean = [c for c, rs in by_cell.items() if not any(r["diverged"] == "1" for r in rs)]
check(len(clean) > 0 and all(int(by_cell[c][0]["samples_sent"]) == full for c in clean),
      f"a cell without divergence sends all {full} plant samples: {[(c, by_cell[c][0]['samples_sent']) for c in clean]}")
check(all(int(r["samples_sent"]) <= full for r in rows), "no more where an arm diverged (its controller takes no more samples)")
check(all((int(r["samples_dropped"]) > 0) == (float(r["loss"]) > 0) for r in rows), "only lossy cells drop plant samples")
check(all(int(r["neighbour_samples_dropped"]) == 0 for r in rows), "the neighbour links are untouched")

finish()

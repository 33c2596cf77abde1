#!/usr/bin/env python3
"""faults.sweep_dds: `armada sweep --dds` runs every cell over DDS (lockstep); its table equals the
in-process sweep's byte for byte.

usage: sweep_dds.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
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
    r = subprocess.run([armada, "sweep", paper, *grid, "--out", outs[name], *extra], capture_output=True, text=True, timeout=600)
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

finish()

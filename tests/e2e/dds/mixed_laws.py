#!/usr/bin/env python3
"""e2e.dds.mixed_laws: two laws in one network (followers 1 and 3 the paper's adaptive law, 2 and 4 the PD
baseline) over DDS: lockstep equals simulate byte for byte, the report is written, and the PD followers'
diagnostics carry no estimated parameters (the law seam: no Theta_hat outside the paper's law).

usage: mixed_laws.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import json
import os
import re

from dds_common import src, work, check, finish, simulate, run_armada, export_csv

sc = os.path.join(src, "tests/scenarios/mixed-laws.yaml")
out = os.path.join(work, "laws")
r = run_armada(out, "--duration", "3", scenario=sc)
check(r.returncode == 0, "mixed-law run exits 0: " + r.stderr[-500:])
ref = simulate(3, os.path.join(work, "laws-sim"), scenario=sc)
check(open(os.path.join(out, "trajectory.csv")).read() == ref, "mixed-law lockstep trajectory.csv is byte-identical to simulate")
fol = json.load(open(os.path.join(out, "summary.json")))["followers"]
check(len(fol) == 4 and all(not f["diverged"] for f in fol), "four followers, none diverges")
check(os.path.exists(os.path.join(out, "report.html")), "the report is written for a network of mixed laws")
html = open(os.path.join(out, "report.html"), encoding="utf-8").read()
# The true Theta is known to the scenario (builtin plants): the adaptive followers (1: paper,
# 3: composite) get a parameter-error plot; the PD followers, which estimate nothing, none.
plots = sorted(set(re.findall(r'aria-label="Follower (\d) · parameter error"', html)))
check(plots == ["1", "3"], f"parameter-error plots for followers 1 and 3 only, found {plots}")
# The recorded diagnostics: Theta_hat of the paper's followers, none for the PD's.
x = export_csv(os.path.join(out, "run.mcap"), os.path.join(work, "csv"))
check(x.returncode == 0, "export exits 0: " + x.stderr[-300:])
def header(topic):
    return open(os.path.join(work, "csv", topic + ".csv")).readline().strip().split(",")
h1, h2 = header("ControllerDiagnostics_1"), header("ControllerDiagnostics_2")
check(any(c.startswith("theta_hat") for c in h1), "follower 1 (paper) records Theta_hat: " + ",".join(h1)[:200])
rows2 = open(os.path.join(work, "csv", "ControllerDiagnostics_2.csv")).read().splitlines()[1:]
cols = [i for i, c in enumerate(h2) if c.startswith("theta_hat")]
check(len(rows2) > 0 and all(all(r.split(",")[i] == "" for i in cols) for r in rows2),
      "follower 2 (pd) records no estimated parameters")
finish()

#!/usr/bin/env python3
"""e2e.dds.mixed_laws: four laws in one network (follower 1 the paper's adaptive law, 2 the example plugin
examples/laws/task_pid.c, put in by --set, 3 composite adaptation, 4 the PD baseline) over DDS: lockstep equals
simulate byte for byte, the report is written, and each follower's diagnostics carry its own law's named
parameters (Theta_hat for the adaptive ones, the plugin's integral state for 2, none for the PD).

usage: mixed_laws.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import csv
import json
import os
import re

from dds_common import bindir, src, work, check, finish, simulate, run_armada, export_csv

sc = os.path.join(src, "tests/scenarios/mixed-laws.yaml")
plugin = os.path.join(os.path.dirname(os.path.abspath(bindir)), "lib", "libtask_pid.so")
check(os.path.exists(plugin), "the example plugin is built: " + plugin)
sets = ["--set", "followers[1].controller={law: plugin, library: %s, config: {kp: 400, kd: 40, ki: 200, joint_damping: 2}}" % plugin]
out = os.path.join(work, "laws")
r = run_armada(out, "--duration", "3", *sets, scenario=sc)
check(r.returncode == 0, "mixed-law run exits 0: " + r.stderr[-500:])
ref = simulate(3, os.path.join(work, "laws-sim"), scenario=sc, extra=sets)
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
h1, h2, h4 = header("ControllerDiagnostics_1"), header("ControllerDiagnostics_2"), header("ControllerDiagnostics_4")
check(any(c.startswith("theta_hat") for c in h1), "follower 1 (paper) records Theta_hat: " + ",".join(h1)[:200])
check([c for c in h2 if c.startswith("param_")] == ["param_integral_x", "param_integral_y"] and not any(c.startswith("theta_hat") for c in h2),
      "follower 2 (plugin) records its own parameters by name: " + ",".join(h2))
rows2 = list(csv.DictReader(open(os.path.join(work, "csv", "ControllerDiagnostics_2.csv"))))
check(len(rows2) > 0 and all(r["law"] == "task-pid" for r in rows2), "follower 2's diagnostics name its law, task-pid")
check(not any(c.startswith("theta_hat") or c.startswith("param_") for c in h4), "follower 4 (pd) records no parameters: " + ",".join(h4))
# summary.json: each follower's law and its parameters by name, the same in simulate and over DDS.
sim = json.load(open(os.path.join(work, "laws-sim", "summary.json")))["followers"]
check([f.get("law") for f in fol] == ["paper", "task-pid", "composite", "pd"], "summary.json names each follower's law: %s" % [f.get("law") for f in fol])
check([p["name"] for p in fol[1]["parameters"]] == ["integral_x", "integral_y"] and len(fol[0]["parameters"]) == 12 and fol[3]["parameters"] == [],
      "summary.json gives each law's parameters by name")
check(fol == sim, "summary.json followers (laws and parameters too) agree with simulate")
finish()

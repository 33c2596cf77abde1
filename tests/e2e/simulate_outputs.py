#!/usr/bin/env python3
"""End-to-end checks of `armada validate` and `armada simulate` with the real binary.

usage: simulate_outputs.py ARMADA_BINARY SOURCE_DIR WORK_DIR
"""
import csv
import json
import os
import re
import subprocess
import sys

armada, src, work = sys.argv[1:4]
os.makedirs(work, exist_ok=True)
paper = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
known = os.path.join(src, "deploy/scenarios/paper-example-4.1-known-parameters.yaml")
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def run(*args):
    return subprocess.run([armada, *args], capture_output=True, text=True, timeout=600)


# validate: graph, H, eigenvalues of PH + H^T P, spanning tree.
v = run("validate", paper)
check(v.returncode == 0, "validate exits 0")
check("eigenvalues of P H + H^T P: 7.83439 17.8027 39.1973 49.1656" in v.stdout, "validate prints the eigenvalues")
check("4 <- 3: 1" in v.stdout and "2 <- leader: 1" in v.stdout, "validate lists the edges")
check("spanning tree rooted at the leader: yes" in v.stdout, "validate reports the spanning tree")

# simulate the paper example.
out = os.path.join(work, "paper")
r = run("simulate", paper, "--out", out)
check(r.returncode == 0, "simulate exits 0: " + r.stderr.strip())
summary = json.load(open(os.path.join(out, "summary.json")))
check(len(summary["followers"]) == 4, "summary has 4 followers")
for f in summary["followers"]:
    keys = {"id", "t_below", "rms_e_last10", "max_abs_tau", "min_sigma_J", "diverged"}
    check(keys <= set(f), f"follower {f['id']} has {sorted(keys)}")
    check(set(f["t_below"]) == {"0.1", "0.01", "0.001"}, f"follower {f['id']} t_below bounds")
    check(f["diverged"] is False or isinstance(f["diverged"], float), "diverged is false or a time")
check([i["id"] for i in summary["initial"]] == [1, 2, 3, 4], "summary lists the initial values")
check(all(len(i["q"]) == 3 and len(i["qd"]) == 3 and len(i["theta_hat"]) == 12 for i in summary["initial"]),
      "initial q, qd (3) and theta_hat (12)")
check(summary["run"]["steps"] == 60000 and summary["run"]["real_time_factor"] > 0, "run: steps and real-time factor")

with open(os.path.join(out, "trajectory.csv")) as fh:
    rows = list(csv.reader(fh))
header = ("t,follower,x_1,x_2,xd_1,xd_2,e_norm,q_1,q_2,q_3,qd_1,qd_2,qd_3,tau_1,tau_2,tau_3").split(",")
check(rows[0] == header, "trajectory.csv header")
check(len(rows) == 1 + 4 * 6001, f"trajectory.csv has 4 x 6001 rows (has {len(rows) - 1})")
check(rows[1][:2] == ["0", "1"] and rows[-1][:2] == ["60", "4"], "rows run from t = 0 to t = 60")
check(rows[5][0] == "0.01", "sample period 10 ms")
first = {h: float(x) for h, x in zip(header, rows[1])}
check(abs(first["xd_1"] - 4.2) < 1e-12 and abs(first["xd_2"] - 3.9) < 1e-12, "leader x_d(0) = (4.2, 3.9)")

# The initial values in summary.json reproduce the run exactly.
text = open(paper).read()
for i in summary["initial"]:
    explicit = "    initial: {q: %s, qd: %s, theta_hat: %s}\n" % (repr(i["q"]), repr(i["qd"]), repr(i["theta_hat"]))
    text = text.replace("  - id: %d\n" % i["id"], "  - id: %d\n" % i["id"] + explicit)
text = re.sub(r"^seed: \d+", "seed: 999", text, flags=re.M)
replay_yaml = os.path.join(work, "replay.yaml")
open(replay_yaml, "w").write(text)
out2 = os.path.join(work, "replay")
r2 = run("simulate", replay_yaml, "--out", out2)
check(r2.returncode == 0, "replay from summary.json runs: " + r2.stderr.strip())
check(open(os.path.join(out2, "trajectory.csv")).read() == open(os.path.join(out, "trajectory.csv")).read(),
      "replaying summary.json's initial values gives a byte-identical trajectory.csv")

# Known parameters: every follower below 1e-3 within 15 s.
out3 = os.path.join(work, "known")
r3 = run("simulate", known, "--out", out3)
check(r3.returncode == 0, "known-parameters run")
s3 = json.load(open(os.path.join(out3, "summary.json")))
for f in s3["followers"]:
    t = f["t_below"]["0.001"]
    check(t is not None and t <= 15.0, f"known parameters: follower {f['id']} |e| < 1e-3 from t = {t} s (<= 15 s)")

# Bad input: a clear error naming the file, exit code 2, nothing half-written.
bad = os.path.join(src, "tests/scenarios/bad/03-negative-step.yaml")
out4 = os.path.join(work, "bad")
r4 = run("simulate", bad, "--out", out4)
check(r4.returncode == 2, "a bad scenario exits 2")
check(bad in r4.stderr and "time.step: must be > 0" in r4.stderr, "the error names the file and the field")
check(not os.path.exists(os.path.join(out4, "summary.json")), "no output for a bad scenario")

print(f"{len(failures)} failed" if failures else "all checks passed")
sys.exit(1 if failures else 0)

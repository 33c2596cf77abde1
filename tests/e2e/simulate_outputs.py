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

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402
from harness import check, finish, run_facts  # noqa: E402

armada, src, work = sys.argv[1:4]
os.makedirs(work, exist_ok=True)
paper = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
known = os.path.join(src, "deploy/scenarios/paper-example-4.1-known-parameters.yaml")


def run(*args):
    return harness.run(armada, *args)


# validate: graph, H, eigenvalues of PH + H^T P, spanning tree.
v = run("validate", paper)
check(v.returncode == 0, "validate exits 0")
check("eigenvalues of P H + H^T P: 7.83439 17.8027 39.1973 49.1656" in v.stdout, "validate prints the eigenvalues")
check("4 <- 3: 1" in v.stdout and "2 <- leader: 1" in v.stdout, "validate lists the edges")
# What the parser read, as validate prints it: summary.json must say the same.
vt = re.search(r"^  time: step (\S+) s, RK4 sub-step (\S+) s, duration (\S+) s, mode", v.stdout, re.M)
vf = re.search(r"^  followers: (\d+)$", v.stdout, re.M)
check(vt is not None and vf is not None, "validate prints the time settings and the number of followers")
check("spanning tree rooted at the leader: yes (every follower is reachable)\n" in v.stdout, "validate reports the spanning tree")
# ... and the other answer, as computed: "no", naming the graph and the followers the leader
# cannot reach, then the loader's located error; exit 2 (bad input).
for name, graph in (("13-no-spanning-tree.yaml", "graph"), ("39-change-without-spanning-tree.yaml", "graph.changes[0]")):
    path = os.path.join(src, "tests/scenarios/bad", name)
    vn = run("validate", path)
    check(vn.returncode == 2, f"validate {name} exits 2 (got {vn.returncode})")
    check(vn.stdout == f"spanning tree rooted at the leader: no ({graph}: follower 2 cannot be reached)\n",
          f"validate {name} answers no: {vn.stdout.strip()!r}")
    check(vn.stderr.startswith("armada: error: " + path + ":") and "follower 2 cannot be reached" in vn.stderr,
          f"validate {name}: the error names the file and the follower: {vn.stderr.strip()[:160]}")

# simulate the paper example.
out = os.path.join(work, "paper")
r = run("simulate", "--force", paper, "--out", out)
check(r.returncode == 0, "simulate exits 0: " + r.stderr.strip())
summary = json.load(open(os.path.join(out, "summary.json")))
facts = run_facts(summary)
sc = summary["scenario"]
check(vt is not None and (sc["step"], sc["substep"], sc["duration"]) == tuple(float(x) for x in vt.groups()),
      f"summary.json scenario: step, substep and duration as validate read them ({sc})")
check(vf is not None and facts.followers == int(vf.group(1)), f"summary has the scenario's {facts.followers} followers")
for f in summary["followers"]:
    keys = {"id", "t_below", "rms_e_last10", "max_abs_tau", "min_sigma_J", "diverged"}
    check(keys <= set(f), f"follower {f['id']} has {sorted(keys)}")
    check(set(f["t_below"]) == {"0.1", "0.01", "0.001"}, f"follower {f['id']} t_below bounds")
    check(f["diverged"] is False or isinstance(f["diverged"], float), "diverged is false or a time")
ids = [f["id"] for f in summary["followers"]]
check(ids == list(range(1, facts.followers + 1)) and [i["id"] for i in summary["initial"]] == ids, "summary lists the initial values")
check(all(len(i["q"]) == 3 and len(i["qd"]) == 3 and len(i["theta_hat"]) == 12 for i in summary["initial"]),
      "initial q, qd (3) and theta_hat (12)")
check(summary["run"]["steps"] == facts.steps and summary["run"]["real_time_factor"] > 0,
      f"run: steps (duration / step = {facts.steps}) and real-time factor")

with open(os.path.join(out, "trajectory.csv")) as fh:
    rows = list(csv.reader(fh))
header = ("t,follower,x_1,x_2,xd_1,xd_2,e_norm,q_1,q_2,q_3,qd_1,qd_2,qd_3,tau_1,tau_2,tau_3").split(",")
check(rows[0] == header, "trajectory.csv header")
check(len(rows) == 1 + facts.rows, f"trajectory.csv has {facts.followers} x {facts.samples} rows (has {len(rows) - 1})")
check(float(rows[1][0]) == 0 and rows[1][1] == "1" and float(rows[-1][0]) == facts.duration and int(rows[-1][1]) == ids[-1],
      f"rows run from t = 0 to t = {facts.duration} ({rows[1][:2]} ... {rows[-1][:2]})")
check(abs(float(rows[1 + facts.followers][0]) - facts.sample_period) < 1e-12 and "sample_period: 0.01" in open(paper).read(),
      f"sample period {facts.sample_period} s, as the preset says")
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
r2 = run("simulate", "--force", replay_yaml, "--out", out2)
check(r2.returncode == 0, "replay from summary.json runs: " + r2.stderr.strip())
check(open(os.path.join(out2, "trajectory.csv")).read() == open(os.path.join(out, "trajectory.csv")).read(),
      "replaying summary.json's initial values gives a byte-identical trajectory.csv")

# Known parameters: every follower below 1e-3 within 15 s.
out3 = os.path.join(work, "known")
r3 = run("simulate", "--force", known, "--out", out3)
check(r3.returncode == 0, "known-parameters run")
s3 = json.load(open(os.path.join(out3, "summary.json")))
for f in s3["followers"]:
    t = f["t_below"]["0.001"]
    check(t is not None and t <= 15.0, f"known parameters: follower {f['id']} |e| < 1e-3 from t = {t} s (<= 15 s)")

# Bad input: a clear error naming the file, exit code 2, nothing half-written.
bad = os.path.join(src, "tests/scenarios/bad/03-negative-step.yaml")
out4 = os.path.join(work, "bad")
r4 = run("simulate", "--force", bad, "--out", out4)
check(r4.returncode == 2, "a bad scenario exits 2")
check(bad in r4.stderr and "time.step: must be > 0" in r4.stderr, "the error names the file and the field")
check(not os.path.exists(os.path.join(out4, "summary.json")), "no output for a bad scenario")

# validate prints 0, never -0, in H (an off-diagonal -a_ij with a_ij = 0 of a graph given
# by its adjacency; before: "[     1,     -0]").
vm = run("validate", os.path.join(src, "tests/scenarios/good-minimal.yaml"))
h_block = vm.stdout.split("H = L + B")[1].split("P (")[0]
check(vm.returncode == 0 and "[     1,      0]" in h_block, "validate prints H's zeros as 0: " + h_block.strip())
check(re.search(r"(?<![0-9.e])-0(?![0-9.])", h_block) is None, "validate prints no -0 in H")

# Whatever simulate refuses, validate refuses with the same message; a refused simulate
# leaves nothing in --out. Every bad scenario file, both commands.
bad_dir = os.path.join(src, "tests/scenarios/bad")
for name in sorted(os.listdir(bad_dir)):
    if not name.endswith(".yaml") or name.startswith("hosts-"):
        continue
    path = os.path.join(bad_dir, name)
    outd = os.path.join(work, "refused", name)
    rv = run("validate", path)
    rs = run("simulate", "--force", path, "--out", outd)
    same = rv.returncode == 2 and rs.returncode == 2 and rv.stderr == rs.stderr and rv.stderr.startswith("armada: error: " + path + ":")
    check(same, f"{name}: validate and simulate refuse it alike (exit {rv.returncode}/{rs.returncode}): {rv.stderr.strip()[:120]}")
    check(not os.path.exists(outd) or not os.listdir(outd), f"{name}: a refused simulate leaves no output")

# A diverged run: exit 5 (divergence is a result, but the rows after it are not a solution),
# said on the terminal and in summary.json (run.diverged), and no number that was not measured.
out5 = os.path.join(work, "diverged")
r5 = run("simulate", "--force", paper, "--out", out5, "--seed", "1", "--duration", "4")
check(r5.returncode == 5, f"a diverging run exits 5 (got {r5.returncode})")
s5 = json.load(open(os.path.join(out5, "summary.json")))
named = "DIVERGED: " + ", ".join(f"follower {d['id']} at t = {d['at']:g} s" for d in s5["run"]["diverged"])
check(s5["run"]["diverged"] and named in r5.stdout, f"the terminal names the diverged followers and times ({named}): " + r5.stdout[-300:])
div = {d["id"]: d["at"] for d in s5["run"]["diverged"]}
check(2 in div and 1 not in div, f"run.diverged lists follower 2 (the printed gains, seed 1), not follower 1 (got {div})")
for f in s5["followers"]:
    if f["id"] in div:
        check(f["diverged"] == div[f["id"]], f"follower {f['id']}: diverged time agrees with run.diverged")
        check(f["final_e_norm"] is None and f["rms_e_last10"] is None, f"follower {f['id']}: no final / tail error for a diverged follower")
        check(f["measured_steps"] == round(div[f["id"]] / facts.step), f"follower {f['id']}: measured the steps before divergence")
        check(isinstance(f["max_abs_tau"], float) and f["max_abs_tau"] > 0, f"follower {f['id']}: max_abs_tau over the measured steps")
    else:
        check(f["diverged"] is False and isinstance(f["final_e_norm"], float), f"follower {f['id']} did not diverge")

# Diverged at the first step: nothing was measured, so nothing is reported as measured
# (before: final_e_norm 0, max_abs_tau 0, min_sigma_J 1e300).
minimal = os.path.join(src, "tests/scenarios/good-minimal.yaml")
text0 = open(minimal).read().replace("qd: [0, 0]", "qd: [1e200, 1e200]")
assert "1e200" in text0
first_step = os.path.join(work, "diverge-at-0.yaml")
open(first_step, "w").write(text0)
out6 = os.path.join(work, "diverged0")
r6 = run("simulate", "--force", first_step, "--out", out6)
check(r6.returncode == 5 and "DIVERGED: follower 1 at t = 0 s" in r6.stdout, "diverged at t = 0 is reported: " + r6.stdout.strip()[-200:])
s6 = json.load(open(os.path.join(out6, "summary.json")))
for f in s6["followers"]:
    check(f["diverged"] == 0 and f["measured_steps"] == 0, f"follower {f['id']} diverged at its first step")
    check(all(f[k] is None for k in ("final_e_norm", "max_abs_tau", "min_sigma_J", "rms_e_last10")),
          f"follower {f['id']}: null, not 0 / 1e300, for what was never measured: {f}")

# Numeric options: nan / inf and seeds outside 0..2^64-1 are refused with a named error
# (before: --duration nan was ignored, --seed -1 and 2^64 became 2^64 - 1).
for cmd, extra in (("simulate", ["--out", os.path.join(work, "cli")]), ("run", ["--out", os.path.join(work, "cli")]),
                   ("launch", ["--out", os.path.join(work, "cli"), "--host", "a"])):
    for opt, val in (("--duration", "nan"), ("--duration", "inf"), ("--seed", "-1"), ("--seed", "18446744073709551616")):
        rc = run(cmd, minimal, *extra, opt, val)
        check(rc.returncode != 0 and opt in rc.stderr and val in rc.stderr, f"{cmd} {opt} {val} is refused: {rc.stderr.strip()[:100]}")
check(not os.path.exists(os.path.join(work, "cli")), "a refused option writes nothing")
rc = run("compare", minimal, "--seeds", "-1-3")
check(rc.returncode == 2 and "--seeds must look like A-B" in rc.stderr, "compare --seeds -1-3 is refused: " + rc.stderr.strip())
follower = os.path.join(os.path.dirname(armada), "armada-follower")
for opt, val in (("--seed", "-1"), ("--seed", "18446744073709551616"), ("--duration", "nan"), ("--rtf", "nan")):
    rc = subprocess.run([follower, "--scenario", minimal, "--id", "1", opt, val], capture_output=True, text=True, timeout=60)
    check(rc.returncode != 0 and opt in rc.stderr and val in rc.stderr, f"armada-follower {opt} {val} is refused: {rc.stderr.strip()[:100]}")

finish()

#!/usr/bin/env python3
"""End-to-end checks of MuJoCo plants with the real binary: validate, mjcf, simulate, sweep
and compare (short runs).

usage: mujoco_commands.py ARMADA_BINARY SOURCE_DIR WORK_DIR
"""
import csv
import json
import os
import re
import sys
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402
from harness import check, finish, run_facts  # noqa: E402

armada, src, work = sys.argv[1:4]
src = os.path.abspath(src)
os.makedirs(work, exist_ok=True)
scen = os.path.join(src, "deploy/scenarios")
mujoco = os.path.join(scen, "paper-example-4.1-mujoco.yaml")
known = os.path.join(scen, "paper-example-4.1-known-parameters.yaml")
payload = os.path.join(scen, "mujoco-payload.yaml")
recommended = os.path.join(scen, "paper-example-4.1-recommended.yaml")


def run(*args):
    return harness.run(armada, *args)


def trajectory(folder):
    with open(os.path.join(folder, "trajectory.csv")) as fh:
        rows = list(csv.DictReader(fh))
    return rows


def max_q_difference(a, b, followers):
    worst = 0.0
    for ra, rb in zip(a, b):
        if int(ra["follower"]) not in followers:
            continue
        for k in ("q_1", "q_2", "q_3"):
            worst = max(worst, abs(float(ra[k]) - float(rb[k])))
    return worst


# validate names the engine of every follower; the payload's model path is resolved.
v = run("validate", mujoco)
check(v.returncode == 0, "validate of the MuJoCo scenario exits 0: " + v.stderr.strip())
check(v.stdout.count("plant mujoco (generated model, RK4)") == 4, "validate: 4 MuJoCo plants with generated models")
v = run("validate", payload)
check(v.returncode == 0, "validate of the payload scenario exits 0: " + v.stderr.strip())
check(re.search(r"1: .*plant mujoco \(.*deploy/models/paper-arm-1-payload\.xml, RK4\)", v.stdout) is not None,
      "validate: follower 1 runs deploy/models/paper-arm-1-payload.xml")
bad = os.path.join(src, "tests/scenarios/bad/mujoco-05-length-mismatch.yaml")
v = run("validate", bad)
check(v.returncode == 2 and "joint 'elbow': link 2 is 1.6 m long in the model" in v.stderr and not v.stdout,
      "validate refuses a model whose link is too long, naming the joint: " + v.stderr.strip())

# mjcf writes the generated model; an independent XML reader finds the arm in it.
xml_file = os.path.join(work, "follower-2.xml")
r = run("mjcf", mujoco, "--follower", "2", "--out", xml_file)
check(r.returncode == 0 and os.path.exists(xml_file), "mjcf writes the file: " + r.stderr.strip())
root = ET.parse(xml_file).getroot()
joints = root.findall("./worldbody//joint")
check([j.get("name") for j in joints] == ["joint1", "joint2", "joint3"], "mjcf: three hinges joint1..3")
check([float(j.get("damping")) for j in joints] == [5.85, 5.852, 5.856], "mjcf: follower 2's friction as damping")
bodies = root.findall("./worldbody//body")
check([float(b.get("pos").split()[1]) for b in bodies[1:]] == [3.36, 2.38], "mjcf: bodies at the link lengths along +y")
check(root.find(".//site[@name='end_effector']").get("pos") == "0 3.5 0", "mjcf: end_effector site at the tip")
substep = re.search(r"^  substep: ([0-9.]+)", open(mujoco).read(), re.M).group(1)
check(root.find("option").get("timestep") == substep and root.find("option").get("gravity") == "0 9.8 0",
      f"mjcf: timestep = time.substep ({substep}), gravity (g1, g2, 0): {root.find('option').attrib}")
r = run("mjcf", mujoco, "--follower", "5", "--out", os.path.join(work, "x.xml"))
check(r.returncode == 2 and "--follower" in r.stderr, "mjcf refuses a follower that does not exist")

# simulate: MuJoCo plants track like the builtin ones (the engines agree to ~1e-15 rad).
runs, facts = {}, {}
for name, path in (("mujoco", mujoco), ("builtin", known), ("payload", payload), ("recommended", recommended)):
    out = os.path.join(work, "simulate-" + name)
    r = run("simulate", "--force", path, "--out", out, "--duration", "2")
    check(r.returncode == 0, f"simulate {name} exits 0: " + r.stderr.strip())
    summary = json.load(open(os.path.join(out, "summary.json")))
    check(all(f["diverged"] is False for f in summary["followers"]), f"simulate {name}: nothing diverged")
    runs[name] = trajectory(out)
    facts[name] = run_facts(summary)
check(len(runs["mujoco"]) == facts["mujoco"].rows and len(runs["builtin"]) == facts["builtin"].rows,
      f"simulate: {facts['mujoco'].followers} x {facts['mujoco'].samples} rows each")
again = os.path.join(work, "simulate-payload-again")
r = run("simulate", "--force", payload, "--out", again, "--duration", "2")
same = open(os.path.join(again, "trajectory.csv"), "rb").read() == open(os.path.join(work, "simulate-payload", "trajectory.csv"), "rb").read()
check(r.returncode == 0 and same, "simulate: a second process writes the same trajectory.csv bytes (MuJoCo is deterministic)")
d = max_q_difference(runs["mujoco"], runs["builtin"], {1, 2, 3, 4})
check(d < 1e-6, f"simulate: MuJoCo and builtin joint angles agree (max |dq| = {d:.2e} rad)")
d1 = max_q_difference(runs["payload"], runs["recommended"], {1})
check(d1 > 1e-3, f"simulate: the payload moves follower 1 differently (max |dq| = {d1:.3f} rad): MuJoCo ran its model")

# sweep with MuJoCo plants (in-process cells).
sweep_out = os.path.join(work, "sweep")
r = run("sweep", "--force", payload, "--delay", "0,0.01", "--loss", "0", "--out", sweep_out, "--duration", "1", "--jobs", "2")
check(r.returncode == 0, "sweep with MuJoCo plants exits 0: " + r.stderr.strip())
with open(os.path.join(sweep_out, "sweep.csv")) as fh:
    rows = list(csv.DictReader(fh))
n = facts["payload"].followers
check(len(rows) == 2 * n and all(r_["diverged"] == "0" and float(r_["rms_e_last10"]) > 0 for r_ in rows),
      f"sweep.csv: 2 cells (delay 0, 0.01) x {n} followers, none diverged")

# compare (its runs take the scenario's duration: a 2 s copy, model path made absolute).
short = os.path.join(work, "payload-2s.yaml")
text = open(payload).read().replace("duration: 60", "duration: 2")
text = text.replace("../models/paper-arm-1-payload.xml", os.path.join(src, "deploy/models/paper-arm-1-payload.xml"))
open(short, "w").write(text)
r = run("compare", short, "--seeds", "1-2")
check(r.returncode == 0, "compare with MuJoCo plants exits 0: " + r.stderr.strip())
rows = [l for l in r.stdout.splitlines() if l.startswith("| mujoco-payload |")]
check(len(rows) == n and all(l.endswith("| 0/2 |") for l in rows), f"compare: {n} rows (a follower each), 0/2 diverged")

finish()

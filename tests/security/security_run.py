#!/usr/bin/env python3
"""DDS Security end to end: Example 4.1 secured (deploy/security/make-certs.sh, `armada run
--secure`) equals `armada simulate` byte for byte, while two rogue participants try to join
it for the whole run: a forged follower-1 whose credentials come from a CA the run does not
trust, and one without any security. Neither may match a torque reader or a joint-state
writer, receive a joint state, or get a torque to plant-1 (its log shows no foreign
sample). A control run without security shows that the same rogue does reach the plant
there, so the secured result is not vacuous. Prints the secured/unsecured step-time ratio
of the two clean runs (bench/dds_security.py measures it more carefully).

usage: security_run.py BIN_DIR SOURCE_DIR WORK_DIR [--duration S]
Exit 77 (ctest SKIP_RETURN_CODE) when openssl is missing.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import check, finish, simulate, skip  # noqa: E402

p = argparse.ArgumentParser()
p.add_argument("bindir")
p.add_argument("src")
p.add_argument("work")
p.add_argument("--duration", type=float, default=5.0)
args = p.parse_args()
armada = os.path.join(args.bindir, "armada")
rogue_exe = os.path.join(args.bindir, "armada_rogue")
paper = os.path.join(args.src, "deploy/scenarios/paper-example-4.1.yaml")


if not shutil.which("openssl"):
    skip("openssl is missing (bash deploy/install-test-deps.sh)")

shutil.rmtree(args.work, ignore_errors=True)
os.makedirs(args.work)
certs = os.path.join(args.work, "certs")
subprocess.run(["bash", os.path.join(args.src, "deploy/security/make-certs.sh"), certs, "--armada", armada], check=True)

reference = simulate(armada, paper, os.path.join(args.work, "sim"), args.duration)


def run_with_rogues(name, secure, rogues):
    """`armada run` (secured or not); once it prints its run id, domain and partition, the rogues start."""
    out = os.path.join(args.work, name)
    cmd = [armada, "run", paper, "--out", out, "--duration", str(args.duration), "--no-progress", "--no-mcap"]
    if secure:
        cmd += ["--secure", certs]
    pr = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    first = pr.stdout.readline()
    m = re.search(r"run (\d+): .* on domain (\d+), partition (\S+), mode", first)
    assert m, first
    run_id, domain, partition = m.groups()
    partition = partition.rstrip(",")
    started = []
    for label, config, env_service in rogues:
        env = dict(os.environ, ARMADA_SERVICE=env_service)
        cmd = [rogue_exe, "--domain", domain, "--partition", partition, "--run-id", run_id, "--id", "1", "--dof", "3",
               "--seconds", "12"]
        if config:
            cmd += ["--dds-config", config]
        started.append((label, subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)))
    rest, _ = pr.communicate(timeout=400)
    print(first + rest, end="", flush=True)
    results = {}
    for label, rp in started:
        o, e = rp.communicate(timeout=60)
        line = o.strip().splitlines()[-1] if o.strip() else "{}"
        results[label] = json.loads(line)
        print(f"rogue {label}: {results[label]}", flush=True)
    return pr.returncode, out, results


def step_us(out):
    run = json.load(open(os.path.join(out, "summary.json")))["run"]
    return run["wall_seconds"] / run["steps"] * 1e6


# Clean runs for the step time (no rogue), then the secured run with the rogues.
rc, plain, _ = run_with_rogues("plain", False, [])
check(rc == 0 and open(os.path.join(plain, "trajectory.csv")).read() == reference, "unsecured run equals simulate")
rc, secured_clean, _ = run_with_rogues("secured-clean", True, [])
check(rc == 0 and open(os.path.join(secured_clean, "trajectory.csv")).read() == reference, "secured run equals simulate")
xml = open(os.path.join(secured_clean, "cyclonedds.xml")).read()
check("<Security>" in xml and "${ARMADA_SERVICE}" in xml, "the secured run's cyclonedds.xml has the <Security> section")

# The forged follower-1: the run's configuration with every security file taken from certs/rogue.
rogue_xml = os.path.join(args.work, "rogue-cyclonedds.xml")
open(rogue_xml, "w").write(xml.replace("file:" + os.path.abspath(certs) + "/", "file:" + os.path.abspath(certs) + "/rogue/"))
rc, secured, rogues = run_with_rogues("secured", True, [("forged-follower-1 (other CA)", "file://" + rogue_xml, "follower-1"),
                                                       ("unsecured", "", "rogue")])
check(rc == 0, "secured run with rogues present exits 0")
check(open(os.path.join(secured, "trajectory.csv")).read() == reference,
      "secured run with rogues present equals simulate byte for byte")
for label, res in rogues.items():
    # It must have started and tried: a participant up in the run's domain and partition,
    # its torques written (to whoever matched: nobody). A rogue that never started (a
    # missing certificate, a bad configuration) proves nothing about security.
    check("error" not in res and res.get("torques_written", 0) > 0,
          f"rogue {label} started and tried: {res.get('torques_written', 0)} torques written ({res.get('error', 'no error')})")
    check(res.get("torque_readers_matched") == 0, f"rogue {label}: no TorqueCommand_1 reader matched its writer")
    check(res.get("joint_writers_matched") == 0, f"rogue {label}: no JointState_1 writer matched its reader")
    check(res.get("joint_states_received") == 0, f"rogue {label}: received no joint state")
plant_log = open(os.path.join(secured, "logs", "plant-1.log")).read()
check("rejected" not in plant_log, "plant-1 saw no foreign torque (nothing rejected in its log)")

# Control: without security the same rogue does reach plant-1 (its 1e4 N m torques wreck the run).
rc, control, ctl = run_with_rogues("control", False, [("unsecured", "", "rogue")])
res = ctl["unsecured"]
check(res.get("torque_readers_matched", 0) >= 1 and res.get("joint_states_received", 0) > 0,
      f"control (no security): the rogue matches plant-1's torque reader and reads joint states ({res})")
traj = os.path.join(control, "trajectory.csv")
changed = rc != 0 or not os.path.exists(traj) or open(traj).read() != reference
check(changed, f"control (no security): the rogue's torques changed the run (armada run exit {rc})")

plain_us, secured_us = step_us(plain), step_us(secured_clean)
print(f"lockstep step: unsecured {plain_us:.1f} us, secured {secured_us:.1f} us, ratio {secured_us / plain_us:.2f} "
      f"({args.duration:g} s simulated, one run each)", flush=True)
finish()

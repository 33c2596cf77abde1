#!/usr/bin/env python3
"""Crash-and-restart tests: `armada run` with faults.crashes SIGKILLs one service mid-run
(and restarts it), and the run must complete with the detection recorded in summary.json.

usage: crash_run.py SERVICE BIN_DIR SOURCE_DIR WORK_DIR [--no-restart] [--realtime] [--processes single|per-service]
SERVICE: leader | topology | logger | plant-2 | follower-3 (any service name of the run)
"""
import csv
import json
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import check, finish, run_facts  # noqa: E402

service, bindir, src, work = sys.argv[1:5]
restart = "--no-restart" not in sys.argv[5:]
realtime = "--realtime" in sys.argv[5:]
armada = os.path.join(bindir, "armada")
os.makedirs(work, exist_ok=True)
processes = sys.argv[sys.argv.index("--processes") + 1] if "--processes" in sys.argv else "single"
# In one process lockstep runs ~10x faster than a process per service: the run must still
# be going when the restart comes (1.5 s of wall time after the kill).
DURATION, KILL_AT, DOWN, LEASE, TIMEOUT = (30 if processes == "single" and not realtime else 8), 2.0, 1.5, 1.0, 2.0


# Example 4.1, 8 s, with the crash. A restart comes 1.5 s (wall) after the kill.
text = open(os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")).read()
assert "  duration: 60\n" in text
text = text.replace("  duration: 60\n", f"  duration: {DURATION}\n  lockstep_timeout: {TIMEOUT}\n")
text += "faults:\n  crashes:\n    - {service: %s, at: %s%s}\n" % (service, KILL_AT, f", restart_after: {DOWN}" if restart else "")
scenario = os.path.join(work, "crash.yaml")
open(scenario, "w").write(text)
out = os.path.join(work, "out")
shutil.rmtree(out, ignore_errors=True)
mode = ["--mode", "realtime", "--rtf", "1"] if realtime else []
r = subprocess.run([armada, "run", scenario, "--out", out, "--no-progress", "--no-report", "--lease", str(LEASE), *mode,
                    "--processes", processes],
                   capture_output=True, text=True, timeout=300)
print(r.stdout[-3000:], r.stderr[-3000:])
check(r.returncode == 0, f"armada run completes with {service} killed at t = {KILL_AT} s (rc {r.returncode})")
check(f"fault: killed {service}" in r.stderr, "the orchestrator reports the kill")
if restart:
    check(f"fault: restarted {service}" in r.stderr, "the orchestrator reports the restart")

summary = json.load(open(os.path.join(out, "summary.json")))
crashes = summary.get("crashes", [])
check(len(crashes) == 1 and crashes[0]["service"] == service, f"summary.json lists the crash of {service}")
c = crashes[0] if crashes else {}
check(c.get("killed_at_s", 0) >= KILL_AT and c.get("killed_at_s", 99) < KILL_AT + 1, f"killed at t = {c.get('killed_at_s')} s")
check(c.get("detected") is True, f"the others detected it: {[(d['by'], d['how'], round(d['after_s'], 2)) for d in c.get('detections', [])]}")
check(c.get("limit_s") == 2 * LEASE, f"the limit is twice the lease ({c.get('limit_s')} s)")
check(c.get("detected_in_time") is True and c.get("detected_after_s", 99) <= 2 * LEASE,
      f"detected {c.get('detected_after_s')} s after the kill, within 2 x lease")
check(c.get("restarted") is restart, f"restarted: {c.get('restarted')}, down {c.get('down_s')} s")
inc = [i for i in summary.get("incidents", []) if i["peer"] == service]
check(any(i["liveliness_lost"] >= 1 for i in inc),
      f"summary.json incidents count the lost liveliness per link: {[(i['service'], i['liveliness_lost'], i['inputs_lost']) for i in inc]}")
notes = "\n".join(c.get("notes", []))
print("notes:\n" + notes)

facts = run_facts(summary)
K = facts.steps  # the last step; the run has steps 0..K
rows = list(csv.DictReader(open(os.path.join(out, "trajectory.csv"))))
last_t = max(float(x["t"]) for x in rows)
check(abs(last_t - DURATION) < 1e-9, f"trajectory.csv reaches the end of the run (t = {last_t})")
if service == "logger":
    rec = summary.get("recording", {})
    first = rec.get("resumed_at_step")
    check(first is not None and round(KILL_AT / facts.step) <= first < K, f"the restarted logger records from step {first}")
    check(summary["run"]["steps"] == K + 1 - (first or 0), f"... to the last step ({summary['run']['steps']} steps)")
    prev = rec.get("previous_files", [])
    check("run.before-restart-1.mcap" in prev and "trajectory.before-restart-1.csv" in prev,
          f"what the killed logger wrote is kept: {prev}")
    # The killed logger's file is readable up to its last chunk, and covers the start.
    e = subprocess.run([armada, "export", os.path.join(out, "run.before-restart-1.mcap"), "--csv", os.path.join(work, "before")],
                       capture_output=True, text=True, timeout=120)
    check(e.returncode == 0, f"armada export reads the killed logger's run.before-restart-1.mcap ({e.stderr.strip()[-200:]})")
    old = list(csv.DictReader(open(os.path.join(out, "trajectory.before-restart-1.csv"))))
    check(len(old) > 0 and float(old[0]["t"]) == 0.0, f"the killed logger's trajectory starts at t = 0 ({len(old)} rows)")
else:
    check(summary["run"]["steps"] == K + 1, f"the logger recorded every step ({summary['run']['steps']} of {K + 1})")

if service.startswith("plant") and restart:
    check("reset to its initial state" in notes, "the restarted plant reports a reset")
    check(f"the joint state of plant {service[6:]} is back" in notes, "its follower takes its state again")
if service.startswith("follower") and restart and not realtime:
    check("resuming from step" in notes, "the restarted follower resumes from its plant's state")
    check(f"torque of follower {service[9:]} is back" in notes, "the logger (and in lockstep its plant) takes its torques again")
if service.startswith("follower") and not restart:
    check(any(d["how"] == "input_lost" and d["by"] == "plant-" + service[9:] for d in c.get("detections", [])),
          "the plant counts the torque as lost and goes on")
if service == "leader":
    check("publishing from step" in notes, "the restarted leader joins where the run is")
    check("the leader state is back" in notes, "the followers take the leader's state again")
if service == "topology":
    by = {d["by"] for d in c.get("detections", []) if d["how"] == "liveliness"}
    followers = {f"follower-{f['id']}" for f in summary["followers"]}
    check(followers <= by, f"every follower sees the topology go ({sorted(by)})")

finish()

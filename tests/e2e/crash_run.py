#!/usr/bin/env python3
"""Crash-and-restart tests: `armada run` with faults.crashes. A service dies by its crash
schedule after step k_kill - 1 and (with restart_after) rejoins at exactly k_r; a lockstep
crash run is byte-identical to `armada simulate` of the same scenario (for a logger crash:
the killed logger's rows plus the restarted one's are simulate's rows at their steps), and
to a second run of itself started while a CPU hog busies both cores: nothing may depend on
the machine's speed.

usage: crash_run.py CASE BIN_DIR SOURCE_DIR WORK_DIR [--no-restart] [--realtime] [--processes single|per-service]
CASE: a service name (leader | topology | logger | plant-2 | follower-3 | ...): Example 4.1,
      4 s, that service killed at 1 s and restarted 0.5 s later;
      shipped: deploy/scenarios/paper-example-4.1-crash.yaml as it is (two crashes);
      logger-down-restart: plant-2 rejoins while the logger is down.
"""
import csv
import io
import json
import multiprocessing
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import check, die, finish, read, run_facts, simulate, tail  # noqa: E402

case, bindir, src, work = sys.argv[1:5]
restart = "--no-restart" not in sys.argv[5:]
realtime = "--realtime" in sys.argv[5:]
armada = os.path.join(bindir, "armada")
os.makedirs(work, exist_ok=True)
processes = sys.argv[sys.argv.index("--processes") + 1] if "--processes" in sys.argv else "single"
LEASE, TIMEOUT = 1.0, 2.0

# The scenario and its crashes [(service, at, restart_after or None)].
if case == "shipped":
    scenario = os.path.join(src, "deploy/scenarios/paper-example-4.1-crash.yaml")
else:
    DURATION = 8 if realtime else 4
    if case == "logger-down-restart":
        crashes = [("plant-2", 1.0, 0.6), ("logger", 1.2, 0.8)]  # plant-2 rejoins at 1.6 s, the logger at 2.0 s
    else:
        crashes = [(case, 1.0, 0.5 if restart else None)]
    text = read(os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml"))
    assert "  duration: 60\n" in text
    text = text.replace("  duration: 60\n", f"  duration: {DURATION}\n  lockstep_timeout: {TIMEOUT}\n")
    text += "faults:\n  crashes:\n" + "".join(
        "    - {service: %s, at: %s%s}\n" % (s, at, "" if r is None else f", restart_after: {r}") for s, at, r in crashes)
    scenario = os.path.join(work, "crash.yaml")
    open(scenario, "w").write(text)

# The schedule in steps, as validate prints it (the one place that reads the scenario).
v = subprocess.run([armada, "validate", scenario], capture_output=True, text=True, timeout=120)
if v.returncode not in (0, 1):
    die(f"armada validate {scenario}: {v.stderr.strip()[-400:]}")
schedule = {}
for line in v.stdout.splitlines():
    # "  plant-2: dies after step 999, down from step 1000 (t = 1 s), rejoins at step 1500 (t = 1.5 s)"
    # "  topology: ..., restarted at once: ..." (it has no steps: back when it is up, at any step >= kill)
    if ": dies after step " in line:
        name = line.strip().split(":")[0]
        kill = int(line.split("down from step ")[1].split(" ")[0])
        back = int(line.split("rejoins at step ")[1].split(" ")[0]) if "rejoins at step" in line else kill if "restarted at once" in line else None
        schedule[name] = (kill, back)
check(len(schedule) >= 1, f"validate prints the crash schedule in steps: {schedule}")

reference = None if realtime else simulate(armada, scenario, os.path.join(work, "simulate"))


def hog():
    while True:
        pass


def armada_run(out, load=False):
    """One `armada run`; with load, while a busy loop runs on each core."""
    shutil.rmtree(out, ignore_errors=True)
    hogs = [multiprocessing.Process(target=hog, daemon=True) for _ in range(os.cpu_count() or 2)] if load else []
    for h in hogs:
        h.start()
    try:
        mode = ["--mode", "realtime", "--rtf", "1"] if realtime else []
        r = subprocess.run([armada, "run", scenario, "--out", out, "--no-progress", "--no-report", "--lease", str(LEASE), *mode,
                            "--processes", processes], capture_output=True, text=True, timeout=900)
    finally:
        for h in hogs:
            h.terminate()
            h.join()
    return r


def rows_of(path):
    return list(csv.DictReader(io.StringIO(read(path))))


def check_run(out, r, label):
    print(tail(r.stdout, 2000), tail(r.stderr, 3000))
    # Realtime: a follower may diverge on a loaded machine (late torques; exit 5, said on the
    # terminal and in summary.json); what this test checks is the crash and the rejoin.
    check(r.returncode == 0 or (realtime and r.returncode == 5), f"{label}: armada run completes, exactly (rc {r.returncode})")
    if r.returncode == 5:
        print(f"note {label}: a follower diverged in this realtime run (late inputs on a loaded machine)")
    for name, (kill, back) in schedule.items():
        check(f"fault: killed {name} at step {kill}" in r.stderr, f"{label}: the kill of {name} at step {kill} is reported")
        if back is not None:
            check(f"fault: restarted {name}" in r.stderr, f"{label}: the restart of {name} is reported")
    summary = json.load(open(os.path.join(out, "summary.json")))
    facts = run_facts(summary)
    if not realtime:
        check(summary["run"].get("exact") is True,
              f"{label}: a scheduled crash is part of the scenario: run.exact ({summary['run'].get('exactness', {}).get('reasons')})")
    crashes = {c["service"]: c for c in summary.get("crashes", [])}
    check(set(crashes) == set(schedule), f"{label}: summary.json lists each crash: {sorted(crashes)}")
    for name, (kill, back) in schedule.items():
        c = crashes.get(name, {})
        check(c.get("killed_at_step") == kill, f"{label}: {name} killed at step {c.get('killed_at_step')} (want {kill})")
        check(c.get("restarted") is (back is not None), f"{label}: {name} restarted: {c.get('restarted')}")
        if back is not None and not realtime and name != "topology":
            check(c.get("rejoined_at_step") == back, f"{label}: {name} rejoined at step {c.get('rejoined_at_step')} (want {back})")
        if back is not None and (realtime or name == "topology"):  # at its tick, or the next not yet due; the topology when up
            check((c.get("rejoined_at_step") or -1) >= back, f"{label}: {name} rejoined at step {c.get('rejoined_at_step')} (>= {back})")
        # Those with step inputs from it know by the schedule at once; the topology and the
        # logger feed no step, and a lease may outlast a fast run: those are not required.
        if name not in ("topology", "logger"):
            check(c.get("detected") is True and c.get("detected_in_time") is True,
                  f"{label}: the others noticed {name}: {[(d['by'], d['how'], round(d['after_s'], 3)) for d in c.get('detections', [])]}")
    traj = os.path.join(out, "trajectory.csv")
    if "logger" in schedule:
        kill, back = schedule["logger"]
        rec = summary.get("recording", {})
        check(rec.get("resumed_at_step") == back, f"{label}: the restarted logger records from step {rec.get('resumed_at_step')}")
        check(summary["run"]["steps"] == facts.steps + 1 - back, f"{label}: ... to the last step ({summary['run']['steps']} steps)")
        prev = rec.get("previous_files", [])
        check("run.before-restart-1.mcap" in prev and "trajectory.before-restart-1.csv" in prev,
              f"{label}: what the killed logger wrote is kept: {prev}")
        e = subprocess.run([armada, "export", "--force", os.path.join(out, "run.before-restart-1.mcap"), "--csv", os.path.join(out, "before")],
                           capture_output=True, text=True, timeout=120)
        check(e.returncode == 0, f"{label}: armada export reads the killed logger's run.before-restart-1.mcap ({e.stderr.strip()[-200:]})")
        before = read(os.path.join(out, "trajectory.before-restart-1.csv")).splitlines()
        after = read(traj).splitlines()
        ref = reference.splitlines()
        every = int(round(summary["scenario"]["sample_period"] / facts.step))
        followers = len(summary["followers"])
        # The killed logger recorded steps 0 .. kill - 1, the restarted one back .. K: exactly
        # simulate's rows of those steps, in order.
        want_before = [ref[0]] + [ref[1 + (k // every) * followers + i] for k in range(0, kill, every) for i in range(followers)]
        want_after = [ref[0]] + [ref[1 + (k // every) * followers + i]
                                 for k in range((back + every - 1) // every * every, facts.steps + 1, every) for i in range(followers)]
        check(before == want_before, f"{label}: trajectory.before-restart-1.csv is simulate's rows of steps 0..{kill - 1} "
                                     f"({len(before) - 1} rows, want {len(want_before) - 1})")
        check(after == want_after, f"{label}: trajectory.csv is simulate's rows of steps {back}..{facts.steps} "
                                   f"({len(after) - 1} rows, want {len(want_after) - 1})")
        return before + after
    text = read(traj)
    if realtime:
        rows = rows_of(traj)
        last_t = max(float(x["t"]) for x in rows)
        check(abs(last_t - facts.duration) < 1e-9, f"{label}: trajectory.csv reaches the end of the run (t = {last_t})")
        check(summary["run"]["steps"] == facts.steps + 1, f"{label}: the logger recorded every step ({summary['run']['steps']})")
        return None
    check(text == reference, f"{label}: trajectory.csv is byte-identical to armada simulate's")
    return text


out = os.path.join(work, "out")
first = check_run(out, armada_run(out), "idle")
summary = json.load(open(os.path.join(out, "summary.json")))
notes = "\n".join(n for c in summary.get("crashes", []) for n in c.get("notes", []))
print("notes:\n" + notes)
if case.startswith("plant") and restart:
    check("reset to its initial state" in notes, "the restarted plant reports a reset")
    check(f"the joint state of plant {case[6:]} is back" in notes, "its follower takes its state again")
if case.startswith("follower") and restart:
    check("resuming from step" in notes, "the restarted follower resumes at its step")
    check(f"torque of follower {case[9:]} is back" in notes, "the logger (and its plant) take its torques again")
if case == "leader" and restart:
    check("publishing from step" in notes, "the restarted leader joins at its step")
    check("the leader state is back" in notes, "the followers take the leader's state again")

if not realtime:
    loaded = os.path.join(work, "out-loaded")
    second = check_run(loaded, armada_run(loaded, load=True), "both cores busy")
    check(first is not None and first == second, "the run under a CPU hog writes the same rows as the idle one")
finish()

#!/usr/bin/env python3
"""e2e.signals: SIGINT and SIGTERM stop a long `armada run` while it goes, in both layouts:
it exits 128 + the signal (130, 143, as orchestrator.hpp promises) within a few seconds,
stops every service (no armada-* process of the run is left), and the logger writes what it
recorded (summary.json with the steps so far, trajectory.csv up to there).

usage: signals.py BIN_DIR SOURCE_DIR WORK_DIR
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import check, finish, tail  # noqa: E402

bindir, src, work = sys.argv[1:4]
armada = os.path.join(bindir, "armada")
scenario = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
STOP_WITHIN = 10  # [s] of wall time from the signal to the exit (the grace is lease + 1 s)


def rows(out):
    try:
        with open(os.path.join(out, "trajectory.csv")) as f:
            return max(0, sum(1 for _ in f) - 1)
    except FileNotFoundError:
        return 0


def processes_of(run_id):
    """armada-* processes of run `run_id` (their command line carries --run-id RUN_ID)."""
    left = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            cmd = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")
        except OSError:
            continue
        if cmd and os.path.basename(cmd[0].decode(errors="replace")).startswith("armada-") and \
                b"--run-id\0" + str(run_id).encode() + b"\0" in b"\0".join(cmd) + b"\0":
            left.append(int(pid))
    return left


for layout in ("single", "per-service"):
    for sig in (signal.SIGINT, signal.SIGTERM):
        label = f"{layout}, {sig.name}"
        out = os.path.join(work, f"{layout}-{sig.name}")
        shutil.rmtree(out, ignore_errors=True)
        # 600 s of simulated time: far longer than any machine takes to reach the signal.
        p = subprocess.Popen([armada, "run", scenario, "--duration", "600", "--out", out, "--no-progress", "--no-report",
                              "--processes", layout], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.time() + 120
        while time.time() < deadline and p.poll() is None and rows(out) < 40:
            time.sleep(0.05)
        going = p.poll() is None and rows(out) >= 40
        check(going, f"{label}: the run is going ({rows(out)} rows recorded)")
        sent = time.time()
        p.send_signal(sig)
        try:
            so, se = p.communicate(timeout=STOP_WITHIN)
            took = time.time() - sent
        except subprocess.TimeoutExpired:
            p.kill()
            so, se = p.communicate()
            took = None
        print(tail(so, 800), tail(se, 1500))
        check(took is not None, f"{label}: armada run exits within {STOP_WITHIN} s of the signal"
                                + (f" ({took:.2f} s)" if took is not None else " (it did not: killed)"))
        check(p.returncode == 128 + sig, f"{label}: exit code {p.returncode} (want {128 + sig})")
        check(f"interrupted ({signal.strsignal(sig)})" in se, f"{label}: it says it was interrupted")
        run_id = so.split(":")[0].split()[-1] if so.startswith("run ") else "?"
        check(run_id != "?", f"{label}: the run's first line names its id ({so[:60]!r})")
        time.sleep(0.2)
        left = processes_of(run_id)
        check(not left, f"{label}: no service of the run is left ({left})")
        try:
            summary = json.load(open(os.path.join(out, "summary.json")))
            steps = summary["run"]["steps"]
            check(0 < steps < 600_000, f"{label}: summary.json says what was recorded ({steps} of 600001 steps)")
            check(summary["run"].get("exact") is False, f"{label}: a run stopped early is not exact")
        except (OSError, ValueError, KeyError) as e:
            check(False, f"{label}: the logger wrote summary.json ({e})")
        check(rows(out) >= 40, f"{label}: trajectory.csv keeps the rows recorded ({rows(out)})")
finish()

#!/usr/bin/env python3
"""e2e.record.killed_logger: A 30 s run whose logger is SIGKILLed once run.mcap holds a few chunks: @mcap/core
still reads the cut file up to its last chunk.

usage: killed_logger.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
"""
import json
import os
import shutil
import signal
import subprocess
import time

from record_common import (armada, work, scenario, idl, check, die, finish, failures, tail, check_mcap,
    require_js_deps, require_armada, complete_chunks, logger_pids)

require_js_deps()
require_armada()
out_dir = os.path.join(work, "run")
shutil.rmtree(out_dir, ignore_errors=True)
mcap = os.path.join(out_dir, "run.mcap")
# The logger in a process of its own, so that it alone can be killed (SIGKILL).
cmd = [armada, "run", scenario, "--mode", "lockstep", "--duration", "30", "--out", out_dir, "--no-progress",
       "--processes", "per-service"]
print("$ " + " ".join(cmd), flush=True)
log = open(os.path.join(work, "armada-run.log"), "w")
run = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
try:
    deadline = time.time() + 20
    chunks = 0
    while time.time() < deadline and run.poll() is None:
        chunks = complete_chunks(mcap)
        if chunks >= 3:
            break
        time.sleep(0.2)
    size = os.path.getsize(mcap) if os.path.exists(mcap) else 0
    check(chunks >= 3, f"run.mcap grew to {chunks} complete chunks ({size} bytes) while the run was going")
    pids = logger_pids(out_dir)
    check(len(pids) == 1, f"found the run's armada-logger via /proc ({pids})")
    for pid in pids:
        os.kill(pid, signal.SIGKILL)
    killed_at = time.time()
    if pids:
        print(f"SIGKILL to armada-logger {pids[0]}; run.mcap is {os.path.getsize(mcap)} bytes", flush=True)
    # The orchestrator notices its logger is gone and stops the run by itself, FAILED (exit
    # 1: a service failed); if it does not within 20 s, that is the failure (it is then
    # stopped only to clean up).
    noticed = True
    try:
        run.wait(timeout=20)
    except subprocess.TimeoutExpired:
        noticed = False
        run.send_signal(signal.SIGINT)
        run.wait(timeout=60)
    print(f"armada run exited {run.returncode}, {time.time() - killed_at:.1f} s after the SIGKILL", flush=True)
    check(noticed, "armada run notices its dead logger and ends by itself within 20 s")
    check(noticed and run.returncode == 1, f"armada run reports the failed run: exit 1 (FAILED), got {run.returncode}")
finally:
    if run.poll() is None:
        run.kill()
        run.wait()
    log.close()
left = logger_pids(out_dir)
check(not left, f"no armada-logger of this run is left ({left})")
if not os.path.isfile(mcap):
    die(f"{mcap} does not exist")
rc, out, err = check_mcap(mcap, "--truncated", "--idl", idl)
n = out["totals"]["messages"] if out else 0
check(rc == 0 and n > 0, f"check_mcap.mjs --truncated decodes {n} messages from the cut file")
if out:
    check(out["complete"] is False, f"the file has no footer (killed), {out.get('bytes_unparsed')} bytes of an unfinished record")
    print(json.dumps({k: v["messages"] for k, v in out["topics"].items()}), flush=True)
if failures:
    logger_log = os.path.join(out_dir, "logs", "logger.log")
    if os.path.exists(logger_log):
        print("--- logs/logger.log (tail)\n" + tail(open(logger_log).read(), 2000), flush=True)
    print("--- armada run output (tail)\n" + tail(open(os.path.join(work, "armada-run.log")).read(), 2000), flush=True)

finish("killed_logger")

#!/usr/bin/env python3
"""e2e.dds.killed_service: Plant 2 killed with SIGKILL mid-run: follower 2 and the logger report its lost
liveliness, follower 2 says what it waits for, every other service keeps running and
exits cleanly on SIGTERM.

usage: killed_service.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import signal
import time

from dds_common import check, finish, Services, recorded_rows, wait_for

s = Services("kill", 30, ("--lease", "1"))
s.start_all()
# Mid-run: the logger has recorded steps (polled, whatever the machine's speed); the run
# then stalls on the dead plant for time.lockstep_timeout (10 s), longer than the checks below.
check(wait_for(lambda: recorded_rows(s.dir) >= 8, 120, "the first recorded rows"), "the run is going (rows recorded)")
check(s.procs["plant-2"].poll() is None and s.procs["logger"].poll() is None, "plant 2 and the logger are running")
s.procs["plant-2"].send_signal(signal.SIGKILL)
killed_at = time.time()
deadline = killed_at + 15
seen = False
while time.time() < deadline and not seen:
    time.sleep(0.2)
    seen = "lost liveliness" in s.log("follower-2") and "lost liveliness" in s.log("logger")
check(seen, f"follower 2 and the logger report plant 2's lost liveliness ({time.time() - killed_at:.1f} s after SIGKILL)")
check(wait_for(lambda: "still waiting" in s.log("follower-2"), 15, "follower 2's stall report"),
      "follower 2 reports what it is waiting for")
alive = [n for n, p in s.procs.items() if n != "plant-2" and p.poll() is not None]
check(not alive, f"every other service keeps running (exited: {alive})")
s.stop()
codes = {n: p.returncode for n, p in s.procs.items()}
# plant 2 was killed (-9); every other service, the logger included, was stopped by the
# SIGTERM and says so: 128 + 15 (what it recorded is kept).
check(all(c == (-9 if n == "plant-2" else 143) for n, c in codes.items()),
      f"services exit cleanly on SIGTERM: {codes}")

finish()

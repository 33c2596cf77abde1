#!/usr/bin/env python3
"""e2e.dds.late_follower: The services started by hand, follower 3 three seconds late: the run waits for it, the
late follower gets its neighbour list from the durable topic, and the run equals simulate.

usage: late_follower.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import os
import time

from dds_common import work, check, finish, simulate, Services

ref = simulate(2, os.path.join(work, "sim"))
s = Services("late", 2)
s.start_all(skip=("follower-3",))
time.sleep(3)
check(s.procs["logger"].poll() is None, "the run waits for the missing follower")
s.start("follower-3", "--id", "3")
rc = s.wait_logger(120)
s.stop()
check(rc == 0, "the logger completes once the late follower joined")
check("neighbour list version 1" in s.log("follower-3"), "the late follower got its neighbour list from the durable topic")
check(open(os.path.join(s.dir, "trajectory.csv")).read() == ref, "the run with a late follower equals simulate")

finish()

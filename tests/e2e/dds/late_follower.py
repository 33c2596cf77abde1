#!/usr/bin/env python3
"""e2e.dds.late_follower: The services started by hand, follower 3 three seconds late: the run waits for it, the
late follower gets its neighbour list from the durable topic, and the run equals simulate.

usage: late_follower.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import os

from dds_common import work, check, finish, simulate, Services, recorded_rows, wait_for

ref = simulate(2, os.path.join(work, "sim"))
s = Services("late", 2)
s.start_all(skip=("follower-3",))
# What shows that the run waits: plant 3 says it waits for its follower's reader before its
# first write, and nothing is recorded (no step can run without follower 3's torque).
check(wait_for(lambda: "waiting for the readers of JointState_3" in s.log("plant-3"), 60, "plant 3 waiting for its readers"),
      "plant 3 waits for the readers of its joint state (follower 3 is missing)")
check(s.procs["logger"].poll() is None and recorded_rows(s.dir) == 0, f"the run waits: nothing recorded ({recorded_rows(s.dir)} rows)")
s.start("follower-3", "--id", "3")
rc = s.wait_logger(120)
s.stop()
check(rc == 0, "the logger completes once the late follower joined")
check("neighbour list version 1" in s.log("follower-3"), "the late follower got its neighbour list from the durable topic")
check(open(os.path.join(s.dir, "trajectory.csv")).read() == ref, "the run with a late follower equals simulate")

finish()

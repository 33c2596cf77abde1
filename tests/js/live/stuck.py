#!/usr/bin/env python3
"""e2e.live.stuck: a lockstep run with no rate limit and one client that subscribes to every
channel and never reads: the run stays exact and the client's drops are counted in summary.json.

usage: stuck.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
"""
import json
import os

from live_common import armada_live_run, bindir, check, finish, quoted, src, stuck_client, work
import harness  # (on the path live_common sets)

# A lockstep run with a client that subscribes to everything and never reads, no rate limit:
# its queue fills, its drops are counted, and the run stays exact.
out = os.path.join(work, "out")
proc, ws, page, lines, pump = armada_live_run(out, mode="lockstep", duration=60, rate=0)
c = stuck_client(ws)
n = c.subscribe_all("TorqueCommand_4")
print(f"stuck client subscribed to {n} channels and reads no more", flush=True)
rc = proc.wait(timeout=240)
pump.join(10)
print(quoted("".join(lines)[-2000:]))
check(rc == 0, f"the lockstep run completes, exact, with a stuck live client (exit {rc})")
summary = json.load(open(os.path.join(out, "summary.json")))
check(summary["run"].get("exact") is True, "summary.json run.exact is true")
# Not only what the product says of itself: the trajectory is simulate's, byte for byte.
ref = harness.simulate(os.path.join(bindir, "armada"), os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml"),
                       os.path.join(work, "sim"), "60")
check(open(os.path.join(out, "trajectory.csv")).read() == ref, "trajectory.csv with a stuck live client equals simulate byte for byte")
cs = summary.get("live", {}).get("clients", [])
if check(len(cs) == 1, f"summary.json live.clients has the stuck client ({len(cs)})"):
    check(cs[0]["dropped"]["queue_full"] > 0, f"its drops are counted (queue_full {cs[0]['dropped']['queue_full']})")
c.sock.close()

finish("stuck")

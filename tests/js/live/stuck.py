#!/usr/bin/env python3
"""e2e.live.stuck: a lockstep run with no rate limit and one client that subscribes to every
channel and never reads: the run stays exact and the client's drops are counted in summary.json.

usage: stuck.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
"""
import json
import os

from live_common import armada_live_run, check, finish, quoted, stuck_client, work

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
cs = summary.get("live", {}).get("clients", [])
if check(len(cs) == 1, f"summary.json live.clients has the stuck client ({len(cs)})"):
    check(cs[0]["dropped"]["queue_full"] > 0, f"its drops are counted (queue_full {cs[0]['dropped']['queue_full']})")
c.sock.close()

finish("stuck")

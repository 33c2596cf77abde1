#!/usr/bin/env python3
"""e2e.live.run: a real realtime `armada run --live` of Example 4.1 with 8 Foxglove clients at once
(check_live_run.mjs): every message decodes and equals run.mcap at its log time, counts as the
rate limit forwards them, no drops; summary.json "live" counts each client.

usage: run.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
"""
import json
import os

from live_common import armada_live_run, check, finish, node, quoted, require_js_deps, work

# A real realtime run with --live: 8 Foxglove clients at once, every message decoded and equal
# to run.mcap, counts as the rate limit forwards them; summary.json "live" counts each client.
require_js_deps()
out = os.path.join(work, "out")
rate, clients = 50, 8
proc, ws, page, lines, pump = armada_live_run(out, rate=rate, duration=4)
try:
    r = node("check_live_run.mjs", ws, "--mcap", os.path.join(out, "run.mcap"), "--rate", rate, "--clients", clients,
             "--timeout", 120, timeout=200)
finally:
    rc = proc.wait(timeout=120)
    pump.join(10)
print(quoted("".join(lines)[-2000:]))
check(rc == 0, f"armada run --live exits 0 ({rc})")
check(r.returncode == 0, f"check_live_run.mjs: {clients} clients, every message decoded and equal to run.mcap, "
                         "counts as the rate limit forwards them")
summary = json.load(open(os.path.join(out, "summary.json")))
live = summary.get("live")
if check(live is not None, "summary.json has a live section"):
    cs = live["clients"]
    check(len(cs) == clients, f"summary.json live.clients: {len(cs)} clients ({clients} expected)")
    check(all(c["data_sent"] > 0 for c in cs), f"every client was sent data ({[c['data_sent'] for c in cs]})")
    check(all(c["dropped"]["queue_full"] == 0 for c in cs), "no reading client lost a message")
    check(live["rate_hz"] == rate, f"live.rate_hz {live['rate_hz']}")

finish("run")

#!/usr/bin/env python3
"""e2e.live.self_test: check_live.mjs can fail. Against armada_live_demo as it is, it passes;
against the demo flipping one byte of one CDR message (recorded as it should have been), and
against the demo dropping one message (recorded, never sent), it must fail, naming the
topic of what went wrong.

usage: self_test.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
"""
import os

from live_common import work, idl, check, finish, node, quoted, require_js_deps, demo_run

require_js_deps()
rate, step, duration, followers = 100, 0.001, 2, 2  # (the demo warns at t = 1 s)
# The 3rd CDR message of step 500 (messages go LeaderState, then per follower EndEffectorState,
# JointState, TorqueCommand: 7 a step): JointState_1 at t = 0.5 s, which the 100 Hz limit forwards.
victim = 500 * (1 + 3 * followers) + 2
for label, extra, want in (("clean", [], None), ("corrupted", ["--corrupt-message", victim], "JointState_1"),
                           ("dropped", ["--drop-message", victim], "JointState_1")):
    record = os.path.join(work, f"{label}.jsonl")
    d = demo_run("--duration", duration, "--step", step, "--rate", rate, "--followers", followers, "--wait-subscribed",
                 "--record", record, *extra)
    try:
        r = node("check_live.mjs", d.hello["url"], "--record", record, "--rate", rate, "--idl", idl, "--timeout", 60)
    finally:
        d.wait(60)
    if want is None:
        check(r.returncode == 0, "clean: check_live.mjs passes the demo as it is" + ("" if r.returncode == 0 else quoted(r.stderr[-1500:])))
    else:
        named = [l for l in r.stderr.splitlines() if l.startswith("FAIL") and want in l]
        check(r.returncode == 1 and named, f"{label}: check_live.mjs fails, naming {want}: {named[:2] or quoted(r.stderr[-800:])}")
finish("live self_test")

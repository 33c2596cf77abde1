#!/usr/bin/env python3
"""e2e.live.foxglove: A 2 s run at 1 kHz, live rate 100 Hz, 2 followers: Foxglove's client subscribes to
every channel (the demo waits for that), decodes every message and compares it with what
the demo recorded; the demo's stats show the client and no drops.

usage: foxglove.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
"""
import json
import os

from live_common import work, idl, check, finish, node, require_js_deps, demo_run

require_js_deps()
record = os.path.join(work, "published.jsonl")
rate, step, duration, followers = 100, 0.001, 2, 2
d = demo_run("--duration", duration, "--step", step, "--rate", rate, "--followers", followers,
             "--wait-subscribed", "--record", record, "--stats", os.path.join(work, "stats.json"))
try:
    r = node("check_live.mjs", d.hello["url"], "--record", record, "--rate", rate, "--idl", idl, "--timeout", 60)
finally:
    rc = d.wait(60)
check(rc == 0, f"armada_live_demo exits 0 ({rc})")
check(r.returncode == 0, "check_live.mjs: every channel subscribed, every message decoded and equal to what was "
                         "published, counts and log times as the rate limit forwards them")
try:
    out = json.loads(r.stdout.strip().splitlines()[-1])
except (ValueError, IndexError):
    out = None
if check(out is not None, "check_live.mjs printed its summary"):
    ch = out["channels"]
    n_cdr = [t for t, c in ch.items() if c["encoding"] == "cdr"]
    check(len(n_cdr) == 1 + 3 * followers, f"{len(n_cdr)} CDR channels (LeaderState + 3 per follower)")
    per_channel = duration * rate  # 2000 steps of 1 ms at 100 Hz: every 10th
    for t in n_cdr + ["armada/live"]:
        c = ch[t]
        check(c["received"] == per_channel and c.get("equal", -1) == per_channel,
              f"{t}: {c['received']} received of {c['published']} published, {c.get('equal')} equal ({per_channel} expected)")
fin = d.final()
if check(fin is not None, "the demo printed its final stats"):
    clients = fin["stats"]["clients"]
    check(len(clients) == 1, f"the server saw one client ({len(clients)})")
    if clients:
        c = clients[0]
        check(c["dropped"] == {"queue_full": 0, "time": 0, "status": 0}, f"no drops ({c['dropped']})")
        check(c["data_sent"] > 0 and c["decimated"] > 0, f"data sent {c['data_sent']}, decimated {c['decimated']}")

finish("foxglove")

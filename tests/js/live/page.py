#!/usr/bin/env python3
"""browser.live.page: A 60 s realtime demo run: the built-in page connects, updates while the run goes and
stays self-contained (headless Chromium).

usage: page.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
"""
import os

from live_common import work, INSTALL_HINT, check, die, finish, node, require_js_deps, demo_run

require_js_deps()
if not os.access(os.environ.get("CHROMIUM") or "/usr/bin/chromium", os.X_OK):
    die(f"no Chromium: {INSTALL_HINT} (or set CHROMIUM)")
record = os.path.join(work, "published.jsonl")
d = demo_run("--duration", 60, "--followers", 3, "--record", record)
try:
    r = node("check_live_page.mjs", d.hello["page"], "--followers", 3, "--screenshot",
             os.path.join(work, "live-page.png"), "--record", record, timeout=150)
finally:
    d.stop()
check(r.returncode == 0, "check_live_page.mjs: the page connects, updates while the run goes, shows the published "
                         "leader, positions and |e| of its time, no console errors, no request to any other address")
check(d.proc.returncode == 0, f"armada_live_demo stops cleanly on SIGINT ({d.proc.returncode})")
fin = d.final()
if check(fin is not None, "the demo printed its final stats"):
    st = fin["stats"]
    check(st["http_requests"] >= 1, f"the page was served over HTTP ({st['http_requests']} requests)")
    check(len(st["clients"]) >= 1 and st["clients"][0]["data_sent"] > 0,
          f"the page's WebSocket received data ({[c['data_sent'] for c in st['clients']]})")

finish("page")

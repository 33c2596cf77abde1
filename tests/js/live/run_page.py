#!/usr/bin/env python3
"""browser.live.run_page: the built-in page in headless Chromium against a real realtime run.

usage: run_page.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
"""
import os
import signal

from live_common import INSTALL_HINT, armada_live_run, check, die, finish, node, require_js_deps, work

# The built-in page against a real realtime run.
require_js_deps()
if not os.access(os.environ.get("CHROMIUM") or "/usr/bin/chromium", os.X_OK):
    die(f"no Chromium: {INSTALL_HINT} (or set CHROMIUM)")
out = os.path.join(work, "out")
proc, ws, page, lines, pump = armada_live_run(out, duration=20, rate=50)
try:
    r = node("check_live_page.mjs", page, "--followers", 4, "--screenshot", os.path.join(work, "live-page.png"), timeout=150)
finally:
    ended_before = proc.poll() is not None  # the run may have reached its end while the page was checked
    proc.send_signal(signal.SIGINT)
    rc = proc.wait(timeout=60)
    pump.join(10)
check(r.returncode == 0, "check_live_page.mjs on a real run: the page connects, updates while the run goes, no "
                         "console errors, no request to any other address")
check(rc == (0 if ended_before else 130), f"armada run {'had ended: exit 0' if ended_before else 'stops on SIGINT: exit 130'} ({rc})")

finish("run_page")

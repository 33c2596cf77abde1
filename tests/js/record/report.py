#!/usr/bin/env python3
"""browser.report: A 2 s lockstep run; report.html renders in headless Chromium: no console error, no
outside request, every plot drawn.

usage: report.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
"""
import os
import shutil
import sys

from record_common import work, check, finish, check_report, require_js_deps, require_chromium, armada_run

require_js_deps()
require_chromium()
out_dir = os.path.join(work, "run")
shutil.rmtree(out_dir, ignore_errors=True)
r = armada_run(out_dir, 2)
check(r.returncode == 0, "armada run exits 0")
report = os.path.join(out_dir, "report.html")
if not check(os.path.isfile(report), f"{report} exists"):
    sys.exit(1)
rc, _ = check_report(report, "--min-svg", "5")
check(rc == 0, "report.html renders in headless Chromium: no console errors, self-contained, >= 5 non-empty <svg>")

finish("report")

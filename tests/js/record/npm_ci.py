#!/usr/bin/env python3
"""js.npm_ci: Installs the npm packages of the independent readers (npm ci from the committed
package-lock.json) into JS_DIR; the fixture js_deps of the other js and browser tests.

usage: npm_ci.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
"""
import os
import shutil
import subprocess
import time

from record_common import jsdir, INSTALL_HINT, check, die, finish, tail, quoted, require_node

v = require_node()
if shutil.which("npm") is None:
    die(f"`npm` is not on PATH: {INSTALL_HINT}")
for f in ("package.json", "package-lock.json", "check_mcap.mjs", "check_report.mjs", "make_fixture.mjs"):
    if not os.path.isfile(os.path.join(jsdir, f)):
        die(f"{jsdir}/{f} is missing (CMake copies it there at configure time)")
env = dict(os.environ, PUPPETEER_SKIP_DOWNLOAD="1", npm_config_update_notifier="false")
cmd = ["npm", "ci", "--no-audit", "--no-fund"]
print(f"node {v}; $ (cd {jsdir} && {' '.join(cmd)})", flush=True)
t0 = time.time()
r = subprocess.run(cmd, cwd=jsdir, capture_output=True, text=True, timeout=280, env=env)
print(quoted(tail(r.stdout + r.stderr, 4000)), flush=True)
check(r.returncode == 0, f"npm ci exits 0 ({time.time() - t0:.1f} s)")
for pkg in ("@mcap/core", "@foxglove/omgidl-parser", "@foxglove/omgidl-serialization", "@foxglove/cdr",
            "@foxglove/wasm-zstd", "@foxglove/wasm-lz4", "puppeteer-core"):
    check(os.path.isfile(os.path.join(jsdir, "node_modules", pkg, "package.json")), f"{pkg} installed")

finish("npm_ci")

"""What the live-server drivers share (e2e.live.foxglove, browser.live.page,
e2e.live.layout; e2e.live.run, e2e.live.stuck, browser.live.run_page with the product):
armada_live_demo (synthetic armada data, real XCDR2) in the background,
checked by independent readers: Foxglove's own WebSocket client with the OMG IDL decoder
(check_live.mjs) and headless Chromium on the built-in page (check_live_page.mjs).

A driver is run as `CASE.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR`. JS_DIR is the build-tree
copy of tests/js where the js.npm_ci test installed node_modules. Missing tools fail the
test: run deploy/install-test-deps.sh. Python standard library only.
"""
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "support"))
from harness import INSTALL_HINT, check, die, finish, node_major, quoted  # noqa: E402,F401
from ws_client import stuck_client  # noqa: E402,F401

if len(sys.argv) != 5:
    sys.exit(f"usage: {os.path.basename(sys.argv[0])} BIN_DIR SOURCE_DIR WORK_DIR JS_DIR")
bindir, src, work, jsdir = sys.argv[1:5]
work = os.path.abspath(work)
os.makedirs(work, exist_ok=True)
demo = os.path.join(bindir, "armada_live_demo")
idl = os.path.join(src, "idl/armada.idl")


def node_flags():
    # A global WebSocket: node 22 has it, node 20.10+ behind a flag.
    return ["--experimental-websocket"] if node_major(18) < 22 else []


def require_js_deps():
    for pkg in ("@foxglove/ws-protocol", "@foxglove/omgidl-serialization", "puppeteer-core"):
        if not os.path.isfile(os.path.join(jsdir, "node_modules", pkg, "package.json")):
            die(f"{jsdir}/node_modules/{pkg} is missing: the js.npm_ci test (fixture js_deps) installs it")
    if not os.access(demo, os.X_OK):
        die(f"{demo} is missing: build the project first")


class demo_run:
    """armada_live_demo in the background; its first stdout line says where it listens."""

    def __init__(self, *args):
        cmd = [demo, *map(str, args)]
        print("$ " + " ".join(cmd), flush=True)
        self.err = open(os.path.join(work, "demo.stderr"), "w")
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=self.err, text=True)
        self.lines = []
        self.hello = None
        ready = threading.Event()

        def pump():
            for line in self.proc.stdout:
                self.lines.append(line)
                if self.hello is None:
                    try:
                        self.hello = json.loads(line)
                    except ValueError:
                        pass
                    ready.set()
            ready.set()

        self.thread = threading.Thread(target=pump, daemon=True)
        self.thread.start()
        if not ready.wait(30) or self.hello is None:
            self.stop()
            die("armada_live_demo did not say where it listens: " + "".join(self.lines)[-1000:])
        print(f"demo listening: {self.hello['url']}", flush=True)

    def wait(self, timeout):
        try:
            rc = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.stop()
            return None
        self.thread.join(10)
        self.err.close()
        return rc

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.thread.join(10)
        if not self.err.closed:
            self.err.close()

    def final(self):
        """The demo's last line: {"published", "steps", "stats"}."""
        for line in reversed(self.lines):
            try:
                j = json.loads(line)
            except ValueError:
                continue
            if "stats" in j:
                return j
        return None


def node(script, *args, timeout=180):
    cmd = ["node", *node_flags(), os.path.join(jsdir, script), *map(str, args)]
    print("$ " + " ".join(cmd), flush=True)
    t0 = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=jsdir)
    print(f"  (exit {r.returncode}, {time.time() - t0:.1f} s)", flush=True)
    print(quoted(r.stdout[-3000:] + r.stderr[-6000:]), flush=True)
    return r


def armada_live_run(out, *extra, mode="realtime", duration=4, rate=50):
    """`armada run` of Example 4.1 with --live 127.0.0.1:0; returns (proc, ws_url, page_url, lines).
    The run prints where its live view listens on stderr ("live view on http://...")."""
    armada = os.path.join(bindir, "armada")
    cmd = [armada, "run", os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml"), "--mode", mode, "--duration",
           str(duration), "--live", "127.0.0.1:0", "--live-rate", str(rate), "--out", out, "--force", "--no-progress",
           "--no-report", *map(str, extra)]
    print("$ " + " ".join(cmd), flush=True)
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines, url = [], {}
    ready = threading.Event()

    def pump():
        for line in proc.stdout:
            lines.append(line)
            m = re.search(r"live view on (http://[^/ ]+/) \(Foxglove: (ws://\S+)\)", line)
            if m:
                url["page"], url["ws"] = m.group(1), m.group(2)
                ready.set()
        ready.set()

    t = threading.Thread(target=pump, daemon=True)
    t.start()
    if not ready.wait(60) or "ws" not in url:
        proc.kill()
        die("armada run did not say where its live view listens:\n" + quoted("".join(lines)[-3000:]))
    print(f"live view: {url['ws']}", flush=True)
    return proc, url["ws"], url["page"], lines, t

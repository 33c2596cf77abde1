#!/usr/bin/env python3
"""The live server checked by independent readers: Foxglove's own WebSocket client with the
OMG IDL decoder (check_live.mjs) and headless Chromium on the built-in page
(check_live_page.mjs), both against armada_live_demo (synthetic armada data, real XCDR2).

usage: live_e2e.py CASE BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
CASE:
  foxglove  a 2 s run at 1 kHz, live rate 100 Hz, 2 followers; the client subscribes to every
            channel (the demo waits for that), decodes every message and compares it with
            what the demo recorded; the demo's stats must show the client and no drops
  page      a 20 s realtime run; the page must connect, update and stay self-contained
  layout    deploy/foxglove/armada-layout.json names only topics and members that exist
With the product (`armada run --live 127.0.0.1:0` of Example 4.1):
  run       realtime, 8 Foxglove clients at once (check_live_run.mjs): every message decodes and
            equals run.mcap at its log time, counts as the rate limit forwards them, no drops
  stuck     lockstep, no rate limit, one client that subscribes to everything and never reads:
            the run stays exact and the client's drops are counted in summary.json
  run_page  the built-in page in headless Chromium against a realtime run

JS_DIR is the build-tree copy of tests/js where the js.npm_ci test installed node_modules.
Missing tools fail the test: run deploy/install-test-deps.sh. Python standard library only.
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from ws_client import stuck_client  # noqa: E402

case, bindir, src, work, jsdir = sys.argv[1:6]
work = os.path.abspath(work)
os.makedirs(work, exist_ok=True)
demo = os.path.join(bindir, "armada_live_demo")
idl = os.path.join(src, "idl/armada.idl")
INSTALL_HINT = "run deploy/install-test-deps.sh (as root or with sudo), then re-run the tests"
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)
    return cond


def die(what):
    print("FAIL " + what, flush=True)
    sys.exit(1)


def quoted(text):
    return "\n".join("    | " + line for line in (text or "").rstrip().splitlines())


def node_flags():
    if shutil.which("node") is None:
        die(f"`node` is not on PATH: {INSTALL_HINT}")
    v = subprocess.run(["node", "--version"], capture_output=True, text=True).stdout.strip()
    m = re.match(r"v(\d+)\.", v)
    if not m or int(m.group(1)) < 18:
        die(f"node {v} is too old (>= 18 needed): {INSTALL_HINT}")
    # A global WebSocket: node 22 has it, node 20.10+ behind a flag.
    return ["--experimental-websocket"] if int(m.group(1)) < 22 else []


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


if case == "foxglove":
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

elif case == "page":
    require_js_deps()
    if not os.access(os.environ.get("CHROMIUM") or "/usr/bin/chromium", os.X_OK):
        die(f"no Chromium: {INSTALL_HINT} (or set CHROMIUM)")
    d = demo_run("--duration", 60, "--followers", 3)
    try:
        r = node("check_live_page.mjs", d.hello["page"], "--followers", 3, "--screenshot",
                 os.path.join(work, "live-page.png"), timeout=150)
    finally:
        d.stop()
    check(r.returncode == 0, "check_live_page.mjs: the page connects, updates while the run goes, no console "
                             "errors, no request to any other address")
    check(d.proc.returncode == 0, f"armada_live_demo stops cleanly on SIGINT ({d.proc.returncode})")
    fin = d.final()
    if check(fin is not None, "the demo printed its final stats"):
        st = fin["stats"]
        check(st["http_requests"] >= 1, f"the page was served over HTTP ({st['http_requests']} requests)")
        check(len(st["clients"]) >= 1 and st["clients"][0]["data_sent"] > 0,
              f"the page's WebSocket received data ({[c['data_sent'] for c in st['clients']]})")

elif case == "run":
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

elif case == "stuck":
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

elif case == "run_page":
    # The built-in page against a real realtime run.
    require_js_deps()
    if not os.access(os.environ.get("CHROMIUM") or "/usr/bin/chromium", os.X_OK):
        die(f"no Chromium: {INSTALL_HINT} (or set CHROMIUM)")
    out = os.path.join(work, "out")
    proc, ws, page, lines, pump = armada_live_run(out, duration=20, rate=50)
    try:
        r = node("check_live_page.mjs", page, "--followers", 4, "--screenshot", os.path.join(work, "live-page.png"), timeout=150)
    finally:
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(timeout=60)
        pump.join(10)
    check(r.returncode == 0, "check_live_page.mjs on a real run: the page connects, updates while the run goes, no "
                             "console errors, no request to any other address")
    check(rc in (0, 130), f"armada run stops on SIGINT ({rc})")

elif case == "layout":
    # deploy/foxglove/armada-layout.json: every panel of the tree is configured, and every
    # message path names a topic the server advertises for a 4-follower run and a member
    # that the topic's type has (IDL) or the armada/live JSON schema defines.
    if not os.access(demo, os.X_OK):
        die(f"{demo} is missing: build the project first")
    layout = json.load(open(os.path.join(src, "deploy/foxglove/armada-layout.json")))
    cfg = layout["configById"]

    def panels(node):
        if isinstance(node, str):
            return [node]
        return panels(node["first"]) + panels(node["second"])

    used = panels(layout["layout"])
    for tab in (c for k, c in cfg.items() if k.startswith("Tab!")):
        used += [t["layout"] for t in tab["tabs"]]
    check(set(used) == set(cfg), f"panels in the tree = configured panels ({sorted(set(used) ^ set(cfg))} differ)")
    d = demo_run("--duration", 0.01, "--realtime-factor", 0, "--followers", 4)
    d.wait(30)
    topics = set(d.hello["channels"])
    idl_text = open(idl).read()
    members = {}
    for m in re.finditer(r"struct\s+(\w+)\s*\{(.*?)\};", idl_text, re.S):
        members[m.group(1)] = set(re.findall(r"(\w+)\s*;", re.sub(r"//.*", "", m.group(2))))
    paths = [p["value"] for c in cfg.values() for p in c.get("paths", [])]
    paths += [c["topicToRender"] for c in cfg.values() if "topicToRender" in c]
    check(len(paths) >= 10, f"{len(paths)} message paths in the layout")
    for p in paths:
        m = re.match(r'^(?:"([^"]+)"|([A-Za-z0-9_/]+))(?:\.(\w+))?', p)
        topic, member = (m.group(1) or m.group(2)), m.group(3)
        check(topic in topics, f"{p}: topic {topic} is advertised")
        if member and topic == "armada/live":
            check(member == "followers", f"{p}: armada/live has member {member}")
        elif member:
            type_name = re.sub(r"_\d+$", "", topic)
            check(member in members.get(type_name, set()), f"{p}: {type_name} has member {member}")

else:
    die(f"unknown case {case!r}")

print(f"{case}: {'FAILED (' + str(len(failures)) + ')' if failures else 'all checks passed'}", flush=True)
sys.exit(1 if failures else 0)

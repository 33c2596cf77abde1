"""What the independent-reader drivers share (js.npm_ci, js.self_test, e2e.record.*,
browser.report, browser.sweep): armada's run.mcap and report.html checked with the official
MCAP / OMG IDL readers from npm (check_mcap.mjs) and with headless Chromium
(check_report.mjs).

A driver is run as `CASE.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR [--xcdr1]`. JS_DIR is the build-tree
copy of tests/js (package.json, package-lock.json, *.mjs) where npm ci puts node_modules.
--xcdr1: the runs have dds.representation: xcdr1 (armada_run adds the --set).
Missing tools fail the test: run deploy/install-test-deps.sh. Python standard library only.
"""
import json
import os
import re
import struct
import subprocess
import sys
import time
from decimal import Decimal

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "support"))
from harness import (INSTALL_HINT, check, die, failures, finish, node_major, quoted,  # noqa: E402,F401
                     scenario_followers, tail)

if len(sys.argv) not in (5, 6) or sys.argv[5:] not in ([], ["--xcdr1"]):
    sys.exit(f"usage: {os.path.basename(sys.argv[0])} BIN_DIR SOURCE_DIR WORK_DIR JS_DIR [--xcdr1]")
bindir, src, work, jsdir = sys.argv[1:5]
xcdr1 = sys.argv[5:] == ["--xcdr1"]
work = os.path.abspath(work)
os.makedirs(work, exist_ok=True)
armada = os.path.join(bindir, "armada")
scenario = os.path.join(src, "tests/scenarios/good-minimal.yaml")
idl = os.path.join(src, "idl/armada.idl")


def chromium():
    return os.environ.get("CHROMIUM") or "/usr/bin/chromium"


def require_node():
    return node_major(18)


def require_js_deps():
    require_node()
    if not os.path.isdir(os.path.join(jsdir, "node_modules", "@mcap", "core")):
        die(f"{jsdir}/node_modules is missing: the js.npm_ci test (fixture js_deps) installs it")


def require_chromium():
    if not os.access(chromium(), os.X_OK):
        die(f"no Chromium at {chromium()}: {INSTALL_HINT} (or set CHROMIUM)")


def require_armada():
    if not os.access(armada, os.X_OK):
        die(f"{armada} is missing: build the project first")


def node(script, *args, timeout=240):
    cmd = ["node", os.path.join(jsdir, script), *map(str, args)]
    print("$ " + " ".join(cmd), flush=True)
    t0 = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=jsdir)
    print(f"  (exit {r.returncode}, {time.time() - t0:.1f} s)", flush=True)
    return r


def check_mcap(*args):
    """Runs check_mcap.mjs; returns (returncode, parsed JSON or None, stderr)."""
    r = node("check_mcap.mjs", *args)
    try:
        out = json.loads(r.stdout)
    except ValueError:
        out = None
    if r.stderr.strip():
        print(quoted(tail(r.stderr, 4000)), flush=True)
    return r.returncode, out, r.stderr


def check_report(*args):
    r = node("check_report.mjs", *args, timeout=180)
    print(quoted(r.stdout + r.stderr), flush=True)
    return r.returncode, r.stdout + r.stderr


# ---- scenario: just what the expected counts need (stdlib only: no YAML parser) ----------
def section(text, key):
    """The text of top-level key `key`: its flow mapping or its indented block."""
    m = re.search(rf"^{key}:(.*(?:\n[ \t]+.*|\n\s*#.*)*)", text, re.M)
    return m.group(1) if m else ""


def number_in(sec, key):
    m = re.search(rf"\b{key}:\s*([0-9.eE+-]+)\s*[,}}\n]", sec + "\n")
    return Decimal(m.group(1)) if m else None


def scenario_facts(path, duration):
    text = open(path).read()
    step = number_in(section(text, "time"), "step")
    assert step and step > 0, f"cannot find time.step in {path}"
    followers = len(re.findall(r"^\s*-\s*id:\s*\d+", section(text, "followers"), re.M))
    assert followers > 0, f"cannot find the followers in {path}"
    K = Decimal(str(duration)) / step
    assert K == K.to_integral_value(), f"duration {duration} is not a whole number of steps {step}"
    # output.sample_period; its default is 10 ms (libs/scenario/include/armada/scenario.hpp).
    sp = number_in(section(text, "output"), "sample_period")
    sp = Decimal("0.01") if sp is None else sp
    every = sp / step
    every = int(every) if every == every.to_integral_value() and every > 0 else None
    return int(K), followers, every


def expected_counts(K, N, every):
    """Per topic, the messages a complete recording of steps 0..K holds."""
    e = {"LeaderState": K + 1}
    for i in range(1, N + 1):
        for t in ("JointState", "EndEffectorState", "TorqueCommand"):
            e[f"{t}_{i}"] = K + 1
        if every:  # every sample_period and the last step (libs/services/src/services.cpp)
            e[f"ControllerDiagnostics_{i}"] = len([k for k in range(K + 1) if k % every == 0 or k == K])
    return e


def armada_run(out, duration, timeout=240):
    require_armada()
    cmd = [armada, "run", scenario, "--mode", "lockstep", "--duration", str(duration), "--out", out, "--no-progress", "--force"]
    if xcdr1:
        cmd += ["--set", "dds.representation=xcdr1"]
    print("$ " + " ".join(cmd), flush=True)
    t0 = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    print(f"armada run exited {r.returncode} after {time.time() - t0:.1f} s", flush=True)
    if r.returncode != 0:
        print(quoted(tail(r.stdout + r.stderr, 3000)), flush=True)
    return r


# ---- MCAP prefix walk (to know how many whole chunks a file being written holds) ---------
MAGIC = b"\x89MCAP0\r\n"


def complete_chunks(path):
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError:
        return 0
    if not data.startswith(MAGIC):
        return 0
    pos, chunks = len(MAGIC), 0
    while pos + 9 <= len(data):
        op = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        if pos + 9 + length > len(data):
            break
        if op == 0x06:
            chunks += 1
        pos += 9 + length
    return chunks


def logger_pids(out):
    """armada-logger processes whose command line has --out OUT."""
    want = os.path.realpath(out)
    pids = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/cmdline", "rb") as f:
                argv = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
        except OSError:
            continue
        if not argv or os.path.basename(argv[0]) != "armada-logger":
            continue
        outs = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--out"]
        outs += [a[len("--out="):] for a in argv if a.startswith("--out=")]
        if any(os.path.realpath(o) == want for o in outs):
            pids.append(int(d))
    return pids

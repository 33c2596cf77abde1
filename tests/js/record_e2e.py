#!/usr/bin/env python3
"""Independent-reader tests: armada's run.mcap and report.html checked with the official
MCAP / OMG IDL readers from npm (check_mcap.mjs) and with headless Chromium (check_report.mjs).

usage: record_e2e.py CASE BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
CASE:
  npm_ci         installs the npm packages (npm ci from package-lock.json) into JS_DIR
  self_test      the checkers on fixtures made by make_fixture.mjs (no armada binary needed)
  readers        a 2 s lockstep run of tests/scenarios/good-minimal.yaml; run.mcap must match
                 summary.json and the counts the scenario implies
  killed_logger  a 30 s run whose logger is SIGKILLed once run.mcap holds a few chunks; the
                 cut file must still give messages
  report         a 2 s lockstep run; report.html must render cleanly in Chromium

JS_DIR is the build-tree copy of tests/js (package.json, package-lock.json, *.mjs) where
npm ci puts node_modules. Missing tools fail the test: run deploy/install-test-deps.sh.
Python standard library only.
"""
import json
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import time
from decimal import Decimal

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import scenario_followers  # noqa: E402

case, bindir, src, work, jsdir = sys.argv[1:6]
work = os.path.abspath(work)
os.makedirs(work, exist_ok=True)
armada = os.path.join(bindir, "armada")
scenario = os.path.join(src, "tests/scenarios/good-minimal.yaml")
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


def tail(text, n=1500):
    text = text or ""
    return text if len(text) <= n else "..." + text[-n:]


def quoted(text):
    """A checker's own output, indented so that its FAIL lines are not read as this test's."""
    return "\n".join("    | " + line for line in text.rstrip().splitlines())


def chromium():
    return os.environ.get("CHROMIUM") or "/usr/bin/chromium"


def require_node():
    if shutil.which("node") is None:
        die(f"`node` is not on PATH: {INSTALL_HINT}")
    v = subprocess.run(["node", "--version"], capture_output=True, text=True).stdout.strip()
    m = re.match(r"v(\d+)\.", v)
    if not m or int(m.group(1)) < 18:
        die(f"node {v} is too old (>= 18 needed): {INSTALL_HINT}")
    return v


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


# ---- cases ---------------------------------------------------------------------------------
if case == "npm_ci":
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

elif case == "self_test":
    require_js_deps()
    require_chromium()
    fx = os.path.join(work, "fixture")
    shutil.rmtree(fx, ignore_errors=True)
    r = node("make_fixture.mjs", fx, idl)
    print(quoted(r.stdout + r.stderr), flush=True)
    if not check(r.returncode == 0, "make_fixture.mjs makes the fixtures"):
        sys.exit(1)
    made = json.loads(r.stdout.strip().splitlines()[-1])
    total = made["messages"]
    f = lambda name: os.path.join(fx, name)  # noqa: E731

    rc, out, err = check_mcap(f("run.mcap"), "--summary", f("summary.json"), "--expect", f("expect.json"), "--idl", idl)
    check(rc == 0 and out and out["ok"], "complete fixture: indexed read, summary.json and expect.json agree")
    if out:
        t = out["topics"]
        check(out["totals"]["messages"] == total, f"all {total} messages read ({out['totals']['messages']})")
        check(out["stream_pass"] == {"messages": total, "complete": True}, "the linear McapStreamReader pass agrees")
        check(out["chunks"]["compression"].get("zstd", 0) > 0 and out["chunks"]["compression"].get("none", 0) > 0,
              f"zstd and uncompressed chunks were read ({out['chunks']})")
        check(t["LeaderState"]["decoded"] == t["LeaderState"]["re_encoded_identical"] == 301,
              "LeaderState: every message decoded and re-encodes to the same bytes")
        check(t["JointState_1"]["step_gaps"] == {"1": 0} and t["JointState_1"]["first_step"] == 0
              and t["JointState_1"]["last_step"] == 300, "JointState_1: steps 0..300 without gaps")
        check(t["ServiceEvent"]["re_encoded_identical"] == 1, "ServiceEvent decodes and re-encodes exactly")
        check([a["name"] for a in out["attachments"]] == ["scenario.yaml", "armada.idl"]
              and [m["name"] for m in out["metadata"]] == ["armada.run"], "attachments and metadata listed")
    # Bytes as Cyclone DDS 0.10.2 sent them (with the IDL they were captured with).
    rc, out, err = check_mcap(f("cyclone.mcap"), "--allow-partial")
    if check(rc == 0 and out is not None, "Cyclone-captured samples: check passes with --allow-partial"):
        t = out["topics"]
        check(t["JointState"]["re_encoded_identical"] == 1 and t["ServiceEvent"]["re_encoded_identical"] == 1,
              "Cyclone's JointState and ServiceEvent bytes decode, and re-encode to the same bytes")
        check(t["NeighbourList"].get("partially_decoded") == 1 and t["NeighbourList"]["senders"] == {"1000": 1},
              "Cyclone's NeighbourList with a sequence of structs: header decoded, the member the reader cannot read reported")
    rc, out, err = check_mcap(f("cyclone.mcap"))
    check(rc == 1 and 'cannot decode member "neighbours"' in err,
          "without --allow-partial, a type Foxglove cannot fully decode fails")
    rc, out, _ = check_mcap(f("run.mcap"), "--truncated")
    check(rc == 0 and out and out["complete"] is True and out["totals"]["messages"] == total,
          "complete fixture read with --truncated: reaches the footer")
    rc, out, _ = check_mcap(f("truncated.mcap"), "--truncated")
    n = out["totals"]["messages"] if out else -1
    check(rc == 0 and out and out["complete"] is False and 0 < n < total and out["bytes_unparsed"] > 0,
          f"truncated fixture: {n} of {total} messages read, the cut record left ({out and out.get('bytes_unparsed')} bytes)")
    rc, _, err = check_mcap(f("truncated.mcap"))
    check(rc == 1 and "McapIndexedReader" in err, "truncated fixture without --truncated fails")
    rc, _, err = check_mcap(f("run.mcap"), "--summary", f("summary-bad.json"))
    check(rc == 1 and "topic JointState_2, sender 2: summary.json says recorded = 302" in err,
          "a recorded count off by one fails, naming the topic")
    rc, _, err = check_mcap(f("run.mcap"), "--expect", f("expect-bad.json"))
    check(rc == 1 and "topic LeaderState: expected 300 messages" in err, "an expected count off by one fails")
    rc, _, err = check_mcap(f("bad-message.mcap"))
    check(rc == 1 and "DHEADER" in err and "cannot decode" in err and "does not account for the bytes" in err,
          "a cut message, an undecodable one and one with unaccounted bytes all fail")
    rc, _, err = check_mcap(f("xcdr1.mcap"))
    check(rc == 1 and "CDR_LE" in err, "an XCDR1 message fails")
    rc, _, err = check_mcap(f("run.mcap"), "--idl", os.path.join(jsdir, "package.json"))
    check(rc == 1 and "verbatim" in err, "--idl: schema data that is not the project's IDL fails")

    before = {d for d in os.listdir("/tmp") if d.startswith("armada-chromium-")}
    rc, text = check_report(f("report-ok.html"), "--min-svg", "5")
    check(rc == 0 and "6 svg (6 with a non-empty box" in text, "clean self-contained report passes")
    rc, text = check_report(f("report-ok.html"), "--min-svg", "7")
    check(rc == 1 and "expected at least 7" in text, "too few <svg> fails")
    rc, text = check_report(f("report-console-error.html"), "--min-svg", "5")
    check(rc == 1 and "console.error: plot data missing" in text, "a console.error fails")
    rc, text = check_report(f("report-external.html"), "--min-svg", "5")
    check(rc == 1 and "not self-contained" in text, "a request for an external resource fails")
    rc, text = check_report(f("report-empty-svg.html"), "--min-svg", "5")
    check(rc == 1 and "empty bounding box" in text, "an <svg> with an empty box fails")
    rc, text = check_report(f("report-page-error.html"), "--min-svg", "5")
    check(rc == 1 and "uncaught" in text, "an uncaught exception fails")
    after = {d for d in os.listdir("/tmp") if d.startswith("armada-chromium-")}
    check(after <= before, f"every temporary Chromium profile was removed ({sorted(after - before)})")

elif case == "readers":
    require_js_deps()
    duration = 2
    K, N, every = scenario_facts(scenario, duration)
    expect = expected_counts(K, N, every)
    print(f"scenario: {N} followers, K = {K} steps, diagnostics every {every} steps; expect {expect}", flush=True)
    out_dir = os.path.join(work, "run")
    shutil.rmtree(out_dir, ignore_errors=True)
    r = armada_run(out_dir, duration)
    check(r.returncode == 0, "armada run exits 0")
    mcap, summary = os.path.join(out_dir, "run.mcap"), os.path.join(out_dir, "summary.json")
    if not check(os.path.isfile(mcap), f"{mcap} exists") or not check(os.path.isfile(summary), f"{summary} exists"):
        sys.exit(1)
    with open(os.path.join(work, "expect.json"), "w") as fh:
        json.dump(expect, fh, indent=2)
    rc, out, err = check_mcap(mcap, "--summary", summary, "--expect", os.path.join(work, "expect.json"), "--idl", idl)
    check(rc == 0 and out is not None and out["ok"], "check_mcap.mjs: every message decodes, summary.json and the expected counts agree")
    if out:
        t = out["topics"]
        print(json.dumps({k: {"messages": v["messages"], "senders": v["senders"]} for k, v in t.items()}), flush=True)
        check(out["totals"]["messages"] > 0 and out["totals"]["decoded"] + out["totals"]["partially_decoded"] == out["totals"]["messages"],
              f"{out['totals']['messages']} messages, all decoded by @foxglove/omgidl-serialization")
        check(len(out["totals"]["run_ids"]) == 1, f"one run_id ({out['totals']['run_ids']})")
        for topic in expect:
            if topic.startswith("ControllerDiagnostics"):
                continue
            want_sender = "0" if topic == "LeaderState" else topic.rsplit("_", 1)[1]
            s = t.get(topic)
            check(s is not None and list(s["senders"]) == [want_sender] and s["first_step"] == 0 and s["last_step"] == K
                  and s["step_gaps"] == {want_sender: 0},
                  f"{topic}: sender {want_sender}, steps 0..{K}, no gaps (lockstep keeps every sample)")

elif case == "killed_logger":
    require_js_deps()
    require_armada()
    out_dir = os.path.join(work, "run")
    shutil.rmtree(out_dir, ignore_errors=True)
    mcap = os.path.join(out_dir, "run.mcap")
    # The logger in a process of its own, so that it alone can be killed (SIGKILL).
    cmd = [armada, "run", scenario, "--mode", "lockstep", "--duration", "30", "--out", out_dir, "--no-progress",
           "--processes", "per-service"]
    print("$ " + " ".join(cmd), flush=True)
    log = open(os.path.join(work, "armada-run.log"), "w")
    run = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.time() + 20
        chunks = 0
        while time.time() < deadline and run.poll() is None:
            chunks = complete_chunks(mcap)
            if chunks >= 3:
                break
            time.sleep(0.2)
        size = os.path.getsize(mcap) if os.path.exists(mcap) else 0
        check(chunks >= 3, f"run.mcap grew to {chunks} complete chunks ({size} bytes) while the run was going")
        pids = logger_pids(out_dir)
        check(len(pids) == 1, f"found the run's armada-logger via /proc ({pids})")
        for pid in pids:
            os.kill(pid, signal.SIGKILL)
        killed_at = time.time()
        if pids:
            print(f"SIGKILL to armada-logger {pids[0]}; run.mcap is {os.path.getsize(mcap)} bytes", flush=True)
        # The orchestrator notices its logger is gone and stops the run; else SIGINT it.
        try:
            run.wait(timeout=10)
        except subprocess.TimeoutExpired:
            run.send_signal(signal.SIGINT)
            run.wait(timeout=60)
        print(f"armada run exited {run.returncode}, {time.time() - killed_at:.1f} s after the SIGKILL", flush=True)
        check(run.returncode != 0, "armada run reports the failed run (non-zero exit)")
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
        log.close()
    left = logger_pids(out_dir)
    check(not left, f"no armada-logger of this run is left ({left})")
    if not os.path.isfile(mcap):
        die(f"{mcap} does not exist")
    rc, out, err = check_mcap(mcap, "--truncated", "--idl", idl)
    n = out["totals"]["messages"] if out else 0
    check(rc == 0 and n > 0, f"check_mcap.mjs --truncated decodes {n} messages from the cut file")
    if out:
        check(out["complete"] is False, f"the file has no footer (killed), {out.get('bytes_unparsed')} bytes of an unfinished record")
        print(json.dumps({k: v["messages"] for k, v in out["topics"].items()}), flush=True)
    if failures:
        logger_log = os.path.join(out_dir, "logs", "logger.log")
        if os.path.exists(logger_log):
            print("--- logs/logger.log (tail)\n" + tail(open(logger_log).read(), 2000), flush=True)
        print("--- armada run output (tail)\n" + tail(open(os.path.join(work, "armada-run.log")).read(), 2000), flush=True)

elif case == "report":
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

elif case == "sweep":
    # armada sweep over a 4 x 4 delay x loss grid of Example 4.1: the table has every cell,
    # losses show in the drop counts, and the heatmap page renders in headless Chromium.
    require_js_deps()
    require_chromium()
    require_armada()
    out_dir = os.path.join(work, "sweep")
    shutil.rmtree(out_dir, ignore_errors=True)
    scenario = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
    delays, losses = ["0", "0.01", "0.05", "0.1"], ["0", "0.1", "0.3", "0.5"]
    n_cells, n_followers = len(delays) * len(losses), scenario_followers(os.path.join(bindir, "armada"), scenario)
    r = subprocess.run([os.path.join(bindir, "armada"), "sweep", scenario, "--delay", ",".join(delays), "--loss", ",".join(losses),
                        "--out", out_dir, "--jobs", "2", "--duration", "5"], capture_output=True, text=True, timeout=600)
    check(r.returncode == 0, "armada sweep exits 0: " + tail(r.stderr))
    import csv as _csv
    rows = list(_csv.DictReader(open(os.path.join(out_dir, "sweep.csv"))))
    check(len(rows) == n_cells * n_followers, f"sweep.csv has {n_cells} cells x {n_followers} followers ({len(rows)} rows)")
    cells = {(row["delay_s"], row["loss"]): row for row in rows}
    check(len(cells) == n_cells, f"{n_cells} distinct (delay, loss) cells")
    for (d, l), row in cells.items():
        sent, dropped = int(row["neighbour_samples_sent"]), int(row["neighbour_samples_dropped"])
        p = float(l)
        sigma = (sent * p * (1 - p)) ** 0.5
        check(abs(dropped - p * sent) <= 5 * sigma + 1, f"cell delay {d} loss {l}: dropped {dropped} of {sent}")
    rc, _ = check_report(os.path.join(out_dir, "sweep.html"), "--min-svg", "0")
    check(rc == 0, "sweep.html renders in headless Chromium without console errors")

else:
    die(f"unknown case {case!r}")

print(f"{case}: {'FAILED (' + str(len(failures)) + ')' if failures else 'all checks passed'}", flush=True)
sys.exit(1 if failures else 0)

#!/usr/bin/env python3
"""js.self_test: check_mcap.mjs and check_report.mjs against fixtures make_fixture.mjs makes (no armada
binary involved): each passes what it must pass and fails what it must fail.

usage: self_test.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
"""
import json
import os
import shutil
import sys

from record_common import (work, jsdir, idl, check, finish, quoted, node, check_mcap, check_report,
    require_js_deps, require_chromium)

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

finish("self_test")

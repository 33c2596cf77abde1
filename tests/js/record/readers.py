#!/usr/bin/env python3
"""e2e.record.readers: A 2 s lockstep run of tests/scenarios/good-minimal.yaml; run.mcap read with the official
@mcap/core readers, every message decoded with Foxglove's OMG IDL decoder; per-topic counts
equal to summary.json and to what the scenario implies. With --xcdr1 (external.record.readers_xcdr1)
the run has dds.representation: xcdr1 and every message must be plain XCDR1, decoded by the
same readers with the same schema and re-encoded byte for byte.

usage: readers.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR [--xcdr1]
"""
import json
import os
import shutil
import sys

from record_common import (work, scenario, idl, check, finish, check_mcap, require_js_deps, scenario_facts,
    expected_counts, armada_run, xcdr1)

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
rc, out, err = check_mcap(mcap, "--summary", summary, "--expect", os.path.join(work, "expect.json"), "--idl", idl,
                          *(["--xcdr1"] if xcdr1 else []))
check(rc == 0 and out is not None and out["ok"], "check_mcap.mjs: every message decodes, summary.json and the expected counts agree")
if out:
    t = out["topics"]
    print(json.dumps({k: {"messages": v["messages"], "senders": v["senders"]} for k, v in t.items()}), flush=True)
    check(out["totals"]["messages"] > 0 and out["totals"]["decoded"] + out["totals"]["partially_decoded"] == out["totals"]["messages"],
          f"{out['totals']['messages']} messages, all decoded by @foxglove/omgidl-serialization")
    check(len(out["totals"]["run_ids"]) == 1, f"one run_id ({out['totals']['run_ids']})")
    if xcdr1:
        check(out["totals"]["partially_decoded"] == 0
              and all(v["encapsulation"] == {"CDR_LE": v["messages"]} and v["re_encoded_identical"] == v["messages"] for v in t.values()),
              "XCDR1: every message CDR_LE, decoded whole (no DHEADER-prefixed member) and re-encoded byte for byte")
    for topic in expect:
        if topic.startswith("ControllerDiagnostics"):
            continue
        want_sender = "0" if topic == "LeaderState" else topic.rsplit("_", 1)[1]
        s = t.get(topic)
        check(s is not None and list(s["senders"]) == [want_sender] and s["first_step"] == 0 and s["last_step"] == K
              and s["step_gaps"] == {want_sender: 0},
              f"{topic}: sender {want_sender}, steps 0..{K}, no gaps (lockstep keeps every sample)")

finish("readers")

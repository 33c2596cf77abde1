#!/usr/bin/env python3
"""e2e.dds.bad_samples: Malformed JointState samples injected into a live run (armada_inject: NaN, wrong
dimension, other run, unknown sender, step backwards): each is rejected, counted and
recorded as a ServiceEvent naming it, and the run still equals simulate.

usage: bad_samples.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import csv
import json
import os
import re
import subprocess

from dds_common import armada, bindir, work, check, finish, simulate, Services, recorded_rows, wait_for

ref = simulate(20, os.path.join(work, "sim"))
s = Services("bad", 20)
s.start_all()
# Into a run that is going (its first rows recorded, polled): the samples must meet the
# readers of follower 1 and the logger, which every rejection event below proves.
check(wait_for(lambda: recorded_rows(s.dir) >= 4, 120, "the first recorded rows"), "the run is going (rows recorded)")
inj = subprocess.run([os.path.join(bindir, "armada_inject"), "--domain", str(s.domain), "--partition", s.partition,
                      "--run-id", str(s.run_id), "--id", "1", "--dof", "3"], capture_output=True, text=True, timeout=60)
check(inj.returncode == 0, "the injector published its samples: " + inj.stderr)
rc = s.wait_logger(300)
s.stop()
# A sample of a step that came before (step_backwards) means a second writer on the
# stream: the run completes but cannot claim to be exact (logger exit 3, not exact;
# run.exact false).
check(rc == 3, f"the run completes and says it is not exact (logger exit {rc})")
summary = json.load(open(os.path.join(s.dir, "summary.json")))
reasons = summary["run"].get("exactness", {}).get("reasons", [])
check(summary["run"].get("exact") is False and any("came again or out of order" in r for r in reasons),
      f"summary.json: run.exact false, because of the repeated steps ({reasons})")
dup = {a["service"]: a["rejected"]["step_backwards"] for a in summary["services"]}
check(dup.get("follower-1", 0) >= 1 and dup.get("logger", 0) >= 1, f"follower 1 and the logger count the backwards sample ({dup})")
# What armada_inject sent to JointState_1, one sample per reason: (run id, sender, step).
injected = {"not_finite": (s.run_id, 1, 1_000_000), "wrong_dimension": (s.run_id, 1, 1_000_001),
            "other_run": (s.run_id + 1, 1, 1_000_002), "unknown_sender": (s.run_id, 1001, 1_000_003),
            "step_backwards": (s.run_id, 1, 0)}
counts = {a["service"]: a["rejected"] for a in summary["services"]}
csvdir = os.path.join(work, "bad-csv")
e = subprocess.run([armada, "export", "--force", os.path.join(s.dir, "run.mcap"), "--csv", csvdir], capture_output=True, text=True)
check(e.returncode == 0, "armada export reads the run: " + e.stderr[-300:])
events = list(csv.DictReader(open(os.path.join(csvdir, "ServiceEvent.csv")))) if e.returncode == 0 else []
# The identity refusals say what was expected: this run's id, the topic's writer.
pattern = re.compile(r"rejected joint sample from sender (\d+) \(step (\d+), run (\d+)\): (\w+) \(count (\d+)\)(?:; (.*))?")
expected_note = {"other_run": f"this run is {s.run_id}", "unknown_sender": "JointState_1 is written by plant-1 (sender 1)"}
for who, sender_id in (("follower-1", 1), ("logger", 1001)):
    # Each rejection the service recorded: its ServiceEvent, parsed.
    seen = {}
    for ev in events:
        m = pattern.fullmatch(ev["text"])
        if ev["service"] == who and m:
            seen.setdefault(m.group(4), []).append((ev, m))
    check(sorted(seen) == sorted(injected), f"{who} recorded a rejection event for exactly the injected reasons ({sorted(seen)})")
    for reason, (run_id, sender, step) in injected.items():
        got = [(ev, m) for ev, m in seen.get(reason, [])
               if (int(m.group(3)), int(m.group(1)), int(m.group(2))) == (run_id, sender, step)]
        ok = len(got) == 1 and all(ev["kind"] == "warning" and int(ev["sender_id"]) == sender_id and int(ev["id"]) == sender_id
                                   and int(ev["related_id"]) == sender and int(ev["step"]) == step
                                   and int(ev["run_id"]) == s.run_id and m.group(5) == "1"
                                   and m.group(6) == expected_note.get(reason) and ev["peer"] == "plant-1" for ev, m in got)
        check(ok, f"{who}: one warning ServiceEvent for the {reason} sample (run {run_id}, sender {sender}, step {step}): "
                  f"{[{k: ev[k] for k in ('kind', 'id', 'related_id', 'step', 'text')} for ev, _ in got] or 'none'}")
        check(counts.get(who, {}).get(reason) == 1, f"{who}: summary.json counts 1 {reason} sample ({counts.get(who)})")
check(open(os.path.join(s.dir, "trajectory.csv")).read() == ref, "bad samples change nothing: the run equals simulate")

finish()

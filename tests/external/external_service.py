#!/usr/bin/env python3
"""external.plant, external.follower (and .per_service): an external service, written from
docs/protocol.md alone (tests/external/plant/, follower/), takes the place of armada's own
in a lockstep run of Example 4.1 (`armada run --external NAME`, the rest in the layout
given): the run is exact, byte-identical to `armada simulate`, and summary.json marks the
service external. With --crash (external.*.restart): the external program is killed
(SIGKILL) mid-run and started again with --restart, as a user would: the run goes on to
its end, reports the lost input and is NOT EXACT (exit 3), as for armada's own service.

usage: external_service.py BIN_DIR SOURCE_DIR WORK_DIR --service NAME --exe PROGRAM
                           [--processes single|per-service] [--crash]
"""
import argparse
import os
import signal

from external_common import check, external_run, finish, load_json, read, services_of, start_external, wait_exit, wait_for
import harness

ap = argparse.ArgumentParser()
ap.add_argument("bindir")
ap.add_argument("src")
ap.add_argument("work")
ap.add_argument("--service", required=True)
ap.add_argument("--exe", required=True)
ap.add_argument("--processes", default="single")
ap.add_argument("--crash", action="store_true")
a = ap.parse_args()
armada = os.path.join(a.bindir, "armada")
paper = os.path.join(a.src, "deploy/scenarios/paper-example-4.1.yaml")
os.makedirs(a.work, exist_ok=True)
duration = "6" if a.crash else "3"

ref = harness.simulate(armada, paper, os.path.join(a.work, "sim"), duration)
out = os.path.join(a.work, "run")
run = external_run(armada, paper, out, [a.service], "--duration", duration, "--processes", a.processes, "--lease", "1")
fields = run.wait_external_line()
check(fields["services"] == [a.service] and fields["protocol"] == 1, f"armada run names the external service: {fields}")
setup = run.setup(a.service)
check(os.path.isfile(setup), f"armada wrote its setup file {setup}")
ext = start_external(a.exe, setup, os.path.join(a.work, a.service + ".log"))

if a.crash:
    # Mid-run (by what the logger recorded, whatever the machine's speed): kill it and start it
    # again as a restart.
    def rows():
        p = os.path.join(out, "trajectory.csv")
        return max(0, len(read(p).splitlines()) - 1) if os.path.exists(p) else 0
    check(wait_for(lambda: rows() >= 4 * 150, 300, "150 samples recorded"), "the run is going")
    ext.send_signal(signal.SIGKILL)
    ext.wait()
    ext = start_external(a.exe, setup, os.path.join(a.work, a.service + ".restart.log"), "--restart")

rc = run.wait()
ext_rc = wait_exit(ext, 120, f"the external {a.service}")
log = read(os.path.join(a.work, a.service + (".restart.log" if a.crash else ".log")))
check(ext_rc == 0, f"the external {a.service} exits 0 (got {ext_rc}):\n{harness.tail(log)}")
summary = load_json(os.path.join(out, "summary.json"))
svc = services_of(summary)
check(summary["run"].get("external") == [a.service], f"summary.json run.external is [{a.service}]: {summary['run'].get('external')}")
# (after a crash its report may not come: the restart's inputs stall as for armada's own service)
check((a.crash and a.service not in svc) or svc.get(a.service, {}).get("external") is True,
      f"summary.json services[] marks {a.service} external")
check(all(not s.get("external") for n, s in svc.items() if n != a.service), "no other service is marked external")
if not a.crash:
    check(rc == 0, f"armada run exits 0 (got {rc}):\n{run.text()}")
    check(summary["run"]["exact"] is True, f"the run is exact: {summary['run'].get('exactness')}")
    check(read(os.path.join(out, "trajectory.csv")) == ref, f"trajectory.csv with the external {a.service} equals simulate's")
else:
    check(rc == 3, f"armada run completes NOT EXACT (exit 3), as for armada's own service killed (got {rc}):\n{run.text()}")
    check(summary["run"]["exact"] is False and summary["run"]["exactness"]["inputs_lost"] >= 1,
          f"the lost input is reported: {summary['run']['exactness']}")
    lines = read(os.path.join(out, "trajectory.csv")).splitlines()
    check(len(lines) == len(ref.splitlines()), f"the run went to its end ({len(lines)} lines, simulate {len(ref.splitlines())})")
    check(any(f"{a.service}" in r for r in summary["run"]["exactness"]["reasons"]) or svc[a.service]["steps"] > 0,
          f"summary.json accounts for the restarted {a.service}: {summary['run']['exactness']['reasons']}")
finish()

#!/usr/bin/env python3
"""e2e.dds.forged: Tampered transport (docs/faults.md, "Forged traffic"): random datagrams change nothing;
forged HEARTBEATs make the lockstep run lose inputs, and it says so (exit 3, run.exact
false).

usage: forged.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import json
import os
import re
import subprocess

from dds_common import armada, bindir, work, paper, check, finish, simulate, recorded_rows, wait_for

# Tampered transport. Random datagrams and "RTPS" + garbage on the run's ports change
# nothing: the run is exact and equals simulate. HEARTBEATs forged in the name of the
# run's writers make readers skip the real samples: the lockstep run loses inputs and
# must say so: exit 3, summary.json run.exact false with the reasons.
# The noise run is long (20 s of simulated time) and each noise burst short (1 s): it is
# checked to be going before and after every burst, so the noise met a running run.
forge = os.path.join(bindir, "armada_forge")
for label, modes, duration, burst in (("noise", ["garbage", "rtps-garbage"], 20, "1"), ("heartbeats", ["heartbeat"], 6, "2")):
    text = open(paper).read().replace("  duration: 60\n", f"  duration: {duration}\n  lockstep_timeout: 1\n")
    scen = os.path.join(work, f"forged-{label}.yaml")
    open(scen, "w").write(text)
    ref = simulate(duration, os.path.join(work, f"sim-{label}"), scenario=scen)
    out = os.path.join(work, label)
    p = subprocess.Popen([armada, "run", scen, "--out", out, "--no-progress", "--no-report", "--force", "--processes", "per-service"],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    first = p.stdout.readline()
    m = re.search(r"on domain (\d+), partition (\S+), mode", first)
    check(m is not None, f"{label}: the run announces its domain and partition ({first.strip()})")
    domain, partition = m.group(1), m.group(2).rstrip(",")
    if label == "noise":
        check(wait_for(lambda: recorded_rows(out) >= 8 or p.poll() is not None, 120, "the first rows") and p.poll() is None,
              f"noise: the run is going before the noise ({recorded_rows(out)} rows recorded)")
    for mode in modes:
        before = recorded_rows(out)
        f = subprocess.run([forge, "--domain", domain, "--partition", partition, "--mode", mode, "--seconds", burst],
                           capture_output=True, text=True, timeout=60)
        check(f.returncode == 0, f"{label}: armada_forge --mode {mode}: {f.stdout.strip()} {f.stderr.strip()}")
        if label == "noise":
            check(p.poll() is None, f"noise: the run is still going after {mode} was sent (rows {before} -> {recorded_rows(out)})")
    rest, _ = p.communicate(timeout=300)
    summary = json.load(open(os.path.join(out, "summary.json")))
    exact, reasons = summary["run"].get("exact"), summary["run"].get("exactness", {}).get("reasons", [])
    if label == "noise":
        check(p.returncode == 0 and exact is True, f"noise: the run is exact and exits 0 (exit {p.returncode}, {reasons})")
        check(open(os.path.join(out, "trajectory.csv")).read() == ref, "noise: the run equals simulate byte for byte")
    else:
        check(p.returncode == 3, f"forged heartbeats: armada run exits 3 (got {p.returncode})")
        check(exact is False and any("given up" in r for r in reasons), f"forged heartbeats: run.exact false, inputs given up ({reasons})")
        check("NOT EXACT" in rest, "forged heartbeats: the terminal says NOT EXACT")

finish()

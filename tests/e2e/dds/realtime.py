#!/usr/bin/env python3
"""e2e.dds.realtime: Realtime at RTF 1 (known parameters, 12 s): within 5 mm of simulate over the last 2 s,
every paced service ticked every step, the loop timing printed and in summary.json.

usage: realtime.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import json
import os

from dds_common import src, work, check, finish, run_facts, simulate, run_armada, catalog_services, rows

# docs/architecture.md, "Time modes": over the last 2 s a realtime run's tracking error is
# within 5 mm of simulate's. This driver holds the run to that claim.
REALTIME_TAIL_S, REALTIME_TAIL_TOLERANCE_M = 2.0, 5e-3
REALTIME_TRACKS_M = 1e-2  # ... and it tracks: |e| below 1 cm over that tail

# The known-parameters preset converges, so a late torque now and then shows as a small
# deviation instead of being amplified as in the adaptive run (see docs/architecture.md, "Time modes").
known = os.path.join(src, "deploy/scenarios/paper-example-4.1-known-parameters.yaml")
out = os.path.join(work, "rt")
r = run_armada(out, "--mode", "realtime", "--rtf", "1", "--duration", "12", scenario=known)
check(r.returncode == 0, "realtime run exits 0: " + r.stderr[-500:])
simulate(12, os.path.join(work, "sim"), scenario=known)
a = rows(open(os.path.join(out, "trajectory.csv")).read())
b = rows(open(os.path.join(work, "sim", "trajectory.csv")).read())
check(len(a) == len(b), f"same number of rows ({len(a)} vs {len(b)})")
worst = max(abs(float(x["x_1"]) - float(y["x_1"])) + abs(float(x["x_2"]) - float(y["x_2"])) for x, y in zip(a, b))
s = json.load(open(os.path.join(out, "summary.json")))
facts = run_facts(s)
tail_from = facts.duration - REALTIME_TAIL_S
tail = [(float(x["e_norm"]), float(y["e_norm"])) for x, y in zip(a, b) if float(x["t"]) >= tail_from]
tail_diff = max(abs(p - q) for p, q in tail)
print(f"realtime vs simulate: max |dx| = {worst:.3g} m over {facts.duration} s; "
      f"max ||e_rt| - |e_sim|| over t >= {tail_from} s = {tail_diff:.3g} m")
# Both converge; late torques (counted in the plant logs) make the difference.
check(tail_diff < REALTIME_TAIL_TOLERANCE_M,
      f"realtime tracking error within {REALTIME_TAIL_TOLERANCE_M * 1e3:g} mm of simulate over t >= {tail_from} s ({tail_diff:.3g} m)")
check(max(p for p, _ in tail) < REALTIME_TRACKS_M,
      f"the realtime run tracks (|e| < {REALTIME_TRACKS_M * 1e3:g} mm over t >= {tail_from} s)")
check(s["run"]["mode"] == "dds-realtime", "summary run mode")
check(0.8 < s["run"]["real_time_factor"] < 1.2, f"real-time factor near 1 ({s['run']['real_time_factor']:.3f})")
timing = s["run"].get("timing", [])
services = sorted(t["service"] for t in timing)
# Paced: the leader, plants and followers (not the topology service nor the logger).
expected = sorted(sv["name"] for sv in catalog_services(known) if sv["name"] not in ("topology", "logger"))
check(services == expected, f"summary run.timing has every paced service ({services})")
for t in timing:
    check(t["ticks"] == facts.steps + 1, f"{t['service']} paced every step, 0..{facts.steps} ({t['ticks']} ticks)")
    check(0 <= t["lateness_p50_us"] <= t["lateness_p99_us"] <= t["lateness_max_us"], f"{t['service']}: p50 <= p99 <= max")
    print(f"    {t['service']:<11} lateness p50 {t['lateness_p50_us']:6.0f} us p99 {t['lateness_p99_us']:6.0f} us "
          f"max {t['lateness_max_us']:6.0f} us, deadline misses {t['deadline_missed']}")
# The run total is the paced services' counts plus the logger's own.
check(isinstance(s["run"].get("deadline_missed"), int) and s["run"]["deadline_missed"] >= sum(t["deadline_missed"] for t in timing),
      f"run.deadline_missed counts every service's misses ({s['run'].get('deadline_missed')})")
check(f"loop timing of {len(expected)} paced services" in r.stdout, "armada run prints the loop timing: " + r.stdout[-300:])

finish()

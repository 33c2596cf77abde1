#!/usr/bin/env python3
"""external.fastdds.lockstep_leader: a Fast DDS 2.9 program (armada_fastdds_leader) in the
place of armada's leader in a lockstep run of Example 4.1 (4 s, `armada run --external leader
--set dds.representation=xcdr1`): the run completes exactly and its trajectory.csv is
byte-identical to `armada simulate`'s; summary.json counts the leader as external, with K + 1
steps; the recording (XCDR1) exports, its LeaderState every step once.

usage: lockstep_leader.py BIN_DIR SOURCE_DIR WORK_DIR --fastdds DIR|missing:WHY
"""
import os

from fastdds_common import (XCDR1, armada, background, catalog_readers, check, export_csv, finish, harness, leader_bin,
                            paper, read_export, simulate, work)

duration = 4
out = os.path.join(work, "run")
readers = catalog_readers("LeaderState")
run = background("armada", armada, "run", paper, "--mode", "lockstep", "--duration", duration, "--set", XCDR1,
                 "--external", "leader", "--out", out, "--no-progress", "--force")
m = run.line(r"^external: services=leader run_id=(\d+) domain=(\d+) partition=(\S+) protocol=1 representation=xcdr1 ")
run_id, domain, partition = m.group(1), m.group(2), m.group(3)
leader = background("leader", leader_bin, "--scenario", paper, "--set", XCDR1, "--mode", "lockstep", "--duration", duration,
                    "--run-id", run_id, "--domain", domain, "--partition", partition, "--readers", ",".join(readers))
rc_leader = leader.wait(240)
rc_run = run.wait(60)
print(harness.quoted(harness.tail(leader.text(), 1500)), flush=True)
check(rc_run == 0, f"armada run exits 0 (exact) ({rc_run}):\n" + harness.quoted(harness.tail(run.text(), 2500)))
check(rc_leader == 0, f"the Fast DDS leader exits 0 after the logger's EVENT_STOPPED ({rc_leader})")
check("external service leader is here" in run.text(), "armada run counted the Fast DDS leader on its EVENT_STARTED")

ref = simulate(duration, os.path.join(work, "sim"))
traj = os.path.join(out, "trajectory.csv")
check(os.path.isfile(traj) and harness.read(traj) == ref, "trajectory.csv is byte-identical to armada simulate's")
s = harness.load_json(os.path.join(out, "summary.json"))
K = harness.run_facts(s).steps
check(s["run"]["external"] == ["leader"], f"summary.json run.external: {s['run'].get('external')}")
check(s["run"].get("exact") is True, f"summary.json run.exact: {s['run'].get('exact')}")
mine = [sv for sv in s["services"] if sv["service"] == "leader"]
check(len(mine) == 1 and mine[0]["external"] and mine[0]["steps"] == K + 1,
      f"summary.json services[leader]: external, {K + 1} steps ({mine})")
r = export_csv(os.path.join(out, "run.mcap"), os.path.join(work, "csv"))
check(r.returncode == 0 and "could not be decoded" not in r.stdout + r.stderr,
      "armada export decodes every XCDR1 message of run.mcap: " + (r.stdout + r.stderr).strip()[-400:])
if r.returncode == 0:
    _, rows = read_export(os.path.join(work, "csv", "LeaderState.csv"))
    check([row[2] for row in rows] == list(range(K + 1)) and all(row[1] == 0 and row[0] == int(run_id) for row in rows),
          f"LeaderState recorded from the Fast DDS leader: steps 0..{K} once each, sender 0, run {run_id}")
finish("lockstep_leader")

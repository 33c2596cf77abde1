#!/usr/bin/env python3
"""external.fastdds.realtime_reader: a realtime `armada run` of Example 4.1 (4 s) with
--set dds.representation=xcdr1, read from outside by a Fast DDS 2.9 program
(armada_fastdds_reader: LeaderState and every EndEffectorState_i): it gets samples up to the
last step, and every one equals what armada recorded (run.mcap via `armada export --csv`,
which also proves the XCDR1 recording decodes).

usage: realtime_reader.py BIN_DIR SOURCE_DIR WORK_DIR --fastdds DIR|missing:WHY
"""
import os
import shutil

from fastdds_common import (XCDR1, armada, background, check, die, export_csv, finish, harness, paper, read_csv, read_export,
                            reader_bin, work)

duration, step = 4, 0.001
K = harness.ticks(duration, step)
N = harness.scenario_followers(armada, paper)
out, got = os.path.join(work, "run"), os.path.join(work, "fastdds")
shutil.rmtree(got, ignore_errors=True)
os.makedirs(got)
run = background("armada", armada, "run", paper, "--mode", "realtime", "--duration", duration, "--set", XCDR1, "--out", out,
                 "--no-progress", "--force")
m = run.line(r"^run (\d+): .* on domain (\d+), partition (\S+), mode realtime")
run_id, domain, partition = m.group(1), m.group(2), m.group(3)
reader = background("reader", reader_bin, "--domain", domain, "--partition", partition, "--followers", N, "--last-step", K,
                    "--out", got, "--timeout-s", 90)
rc_reader = reader.wait(120)
rc_run = run.wait(120)
print(harness.quoted(harness.tail(reader.text(), 2000)), flush=True)
check(rc_run == 0, f"armada run exits 0 ({rc_run}):\n" + harness.quoted(harness.tail(run.text(), 2000)))
check(rc_reader == 0, f"the Fast DDS reader got every topic up to step {K} ({rc_reader})")
r = export_csv(os.path.join(out, "run.mcap"), os.path.join(work, "csv"))
if not check(r.returncode == 0 and "could not be decoded" not in r.stdout + r.stderr,
             "armada export decodes every XCDR1 message of run.mcap: " + (r.stdout + r.stderr).strip()[-400:]):
    die("nothing to compare with")

for topic in ["LeaderState"] + [f"EndEffectorState_{i}" for i in range(1, N + 1)]:
    head_r, recorded = read_export(os.path.join(work, "csv", topic + ".csv"))
    head_f, received = read_csv(os.path.join(got, topic + ".csv"))
    check(head_f == head_r, f"{topic}: the reader's columns are export's ({head_r})")
    by_step = {row[2]: row for row in recorded}
    steps = [row[2] for row in received]
    check(len(set(steps)) == len(steps) and steps == sorted(steps), f"{topic}: {len(steps)} samples, each step once, in order")
    check(K in steps and len(steps) >= K // 2, f"{topic}: the Fast DDS reader got step {K} and at least half of 0..{K}")
    check(all(row[0] == int(run_id) for row in received), f"{topic}: every sample of run {run_id}")
    differ = [row for row in received if by_step.get(row[2]) != row]
    check(not differ, f"{topic}: every sample the reader got equals the recorded one of its step"
          + (f" (first of {len(differ)} differing: {differ[0]} vs {by_step.get(differ[0][2])})" if differ else ""))

summary = harness.load_json(os.path.join(out, "summary.json"))
check(summary["run"]["steps"] == K + 1 and not summary["run"]["diverged"], f"summary.json: {K + 1} steps, no divergence")
finish("realtime_reader")

#!/usr/bin/env python3
"""e2e.faults.lossy_lockstep: Example 4.1 with 50 ms delay and 30% Bernoulli loss on every neighbour link: two
lockstep runs over DDS are identical, identical to simulate with the same faults, drop
what the seed says and record every drop and delay (LinkFaultLog); another fault seed
gives another run.

usage: faults.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import csv
import json
import os
import re
import subprocess

from dds_common import armada, src, work, check, finish, run_facts, simulate, run_armada
from harness import ticks

lossy = os.path.join(src, "deploy/scenarios/paper-example-4.1-lossy.yaml")
# The preset's one rule: every neighbour link delayed and lossy (Bernoulli).
rule = re.search(r"^    - \{links: neighbours, delay: ([0-9.]+), loss: ([0-9.]+)\}$", open(lossy).read(), re.M)
check(rule is not None, "the lossy preset has its rule {links: neighbours, delay: D, loss: P}")
delay, loss = float(rule.group(1)), float(rule.group(2))
T = 5
sim = simulate(T, os.path.join(work, "sim"), scenario=lossy)
outs = []
for name in ("a", "b"):
    out = os.path.join(work, name)
    r = run_armada(out, "--mode", "lockstep", "--duration", str(T), "--no-report", scenario=lossy)
    check(r.returncode == 0, f"lossy lockstep run {name} exits 0: " + r.stderr[-500:])
    outs.append(out)
a, b = (open(os.path.join(o, "trajectory.csv")).read() for o in outs)
check(a == b, "two lockstep runs with the same faults are byte-identical")
check(a == sim, "lockstep over DDS equals simulate with the same faults, byte for byte")
sa = json.load(open(os.path.join(outs[0], "summary.json")))["faults"]
ss = json.load(open(os.path.join(work, "sim", "summary.json")))["faults"]
check(sa["links"] == ss["links"], "per-link fault counts over DDS equal simulate's")
delay_steps = ticks(delay, run_facts.of(outs[0]).step)
nb = [l for l in sa["links"] if not l["link"].startswith("leader")]
sent, dropped = sum(l["sent"] for l in nb), sum(l["dropped"] for l in nb)
sigma = (sent * loss * (1 - loss)) ** 0.5
check(abs(dropped - loss * sent) < 5 * sigma, f"dropped {dropped} of {sent} neighbour samples: {loss:.0%} within 5 sigma")
check(all(l["max_delay_steps"] == delay_steps and l["mean_delay_steps"] == delay_steps for l in nb),
      f"every delivered sample is {delay_steps} steps ({delay} s) late")
check(all(l["dropped"] == 0 for l in sa["links"] if l["link"].startswith("leader")), "leader links untouched")
# Every drop and delay is recorded next to the data: the LinkFaultLog topic of run.mcap.
csvdir = os.path.join(work, "a-csv")
e = subprocess.run([armada, "export", "--force", os.path.join(outs[0], "run.mcap"), "--csv", csvdir], capture_output=True, text=True)
check(e.returncode == 0, "armada export reads the lossy run: " + e.stderr[-300:])
fates = {}
for row in csv.DictReader(open(os.path.join(csvdir, "LinkFaultLog.csv"))):
    key = f"{row['from_id']}->{row['id']}"
    fates.setdefault(key, {"lost": 0, "delayed": 0, "cut": 0})[row["fate"]] += 1
    if row["fate"] == "delayed" and int(row["delay_steps"]) != delay_steps:
        check(False, f"a delayed sample is logged {delay_steps} steps late, got {row}")
for l in nb:
    f = fates.get(l["link"], {"lost": 0, "delayed": 0, "cut": 0})
    check(f["lost"] + f["cut"] == l["dropped"] and f["delayed"] == l["sent"] - l["dropped"],
          f"{l['link']}: the recording logs each of its {l['dropped']} drops and {l['sent'] - l['dropped']} delays ({f})")
clean = simulate(T, os.path.join(work, "clean"))
check(clean != sim, "the faults change the run")
# Another fault seed: another run.
other = os.path.join(work, "other.yaml")
open(other, "w").write(open(lossy).read().replace("\nfaults:\n  links:", "\nfaults:\n  seed: 12345\n  links:"))
check(simulate(T, os.path.join(work, "sim-other"), scenario=other) != sim, "another fault seed gives another run")

finish()

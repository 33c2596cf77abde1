#!/usr/bin/env python3
"""e2e.faults.links: faults on the links beyond the neighbours' end effectors, over DDS in
lockstep, each byte-identical to simulate with the same faults:
  - the leader observer preset with 50 ms delay and 20 % loss on every leader-estimate link;
  - Example 4.1 with 5 ms delay on follower 2's torque link and 10 % loss on follower 3's
    joint-state link (plant 2 applies its controller's torque 5 steps late).
Per-link counts equal simulate's, and the recording's LinkFaultLog logs every drop and
delay of those links (by stream) as the counts say.

usage: link_faults.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
"""
import csv
import json
import os

from dds_common import src, work, check, finish, run_facts, simulate, run_armada, export_csv
from harness import ticks

T = 5
cases = {
    "estimates": ("deploy/scenarios/paper-example-4.1-recommended-observer.yaml", "    - {links: estimates, delay: 0.05, loss: 0.2}\n"),
    "plant": ("deploy/scenarios/paper-example-4.1.yaml",
              "    - {to: 2, stream: torque, delay: 0.005}\n    - {to: 3, stream: joint, loss: 0.1}\n"),
}
for name, (base, rules) in cases.items():
    text = open(os.path.join(src, base)).read()
    check("\nfaults:" not in text, f"{base} has no faults of its own")
    scenario = os.path.join(work, f"{name}.yaml")
    open(scenario, "w").write(text + "faults:\n  links:\n" + rules)
    sim = simulate(T, os.path.join(work, f"{name}-sim"), scenario=scenario)
    clean = simulate(T, os.path.join(work, f"{name}-clean"), scenario=os.path.join(src, base))
    check(sim != clean, f"{name}: the faults change the run")
    out = os.path.join(work, name)
    r = run_armada(out, "--duration", str(T), "--no-report", scenario=scenario)
    check(r.returncode == 0, f"{name}: lockstep run exits 0: " + r.stderr[-500:])
    check(open(os.path.join(out, "trajectory.csv")).read() == sim, f"{name}: trajectory.csv over DDS is byte-identical to simulate's")
    got = json.load(open(os.path.join(out, "summary.json")))
    want = json.load(open(os.path.join(work, f"{name}-sim", "summary.json")))
    check(got["run"].get("exact") is True, f"{name}: run.exact ({got['run'].get('exactness', {}).get('reasons')})")
    check(got["faults"]["links"] == want["faults"]["links"], f"{name}: per-link fault counts over DDS equal simulate's")
    links = {l["link"]: l for l in got["faults"]["links"]}
    step = run_facts(got).step
    if name == "estimates":
        est = {k: l for k, l in links.items() if k.startswith("estimate ")}
        check(len(est) > 0 and all(l["dropped"] > 0 for l in est.values()), f"every estimate link drops samples: {sorted(est)}")
        sent, dropped = sum(l["sent"] for l in est.values()), sum(l["dropped"] for l in est.values())
        sigma = (sent * 0.2 * 0.8) ** 0.5
        check(abs(dropped - 0.2 * sent) < 5 * sigma, f"dropped {dropped} of {sent} estimates: 20% within 5 sigma")
        check(all(l["mean_delay_steps"] == ticks(0.05, step) for l in est.values()), "every delivered estimate is 50 ms late")
        stream_of = {k: ("estimate", int(k.split()[1].split("->")[0]), int(k.split("->")[1])) for k in est}
    else:
        check(links.get("torque->2", {}).get("mean_delay_steps") == ticks(0.005, step), f"torque->2 is 5 steps late: {links.get('torque->2')}")
        check(links.get("torque->2", {}).get("dropped") == 0, "... and loses nothing")
        check(links.get("joint->3", {}).get("dropped", 0) > 0, f"joint->3 drops samples: {links.get('joint->3')}")
        check(not any(k.startswith(("torque->1", "joint->1", "torque->3")) for k in links), "links without a fault are not listed")
        stream_of = {"torque->2": ("torque", 2, 2), "joint->3": ("joint", 3, 3)}
    # Every drop and delay is in the recording, by stream.
    csvdir = os.path.join(work, f"{name}-csv")
    e = export_csv(os.path.join(out, "run.mcap"), csvdir)
    check(e.returncode == 0, f"{name}: armada export: " + e.stderr[-300:])
    fates = {}
    for row in csv.DictReader(open(os.path.join(csvdir, "LinkFaultLog.csv"))):
        key = (row["stream"], int(row["from_id"]), int(row["id"]))
        fates.setdefault(key, {"lost": 0, "delayed": 0, "cut": 0})[row["fate"]] += 1
    for link, key in stream_of.items():
        l, f = links[link], fates.get(key, {"lost": 0, "delayed": 0, "cut": 0})
        delayed = l["sent"] - l["dropped"] if l["mean_delay_steps"] else 0
        check(f["lost"] + f["cut"] == l["dropped"] and f["delayed"] == delayed,
              f"{name}: {link}: LinkFaultLog logs its {l['dropped']} drops and {delayed} delays ({f})")
finish()

#!/usr/bin/env python3
"""End-to-end tests of the DDS services with the real binaries on localhost.

usage: dds_run.py CASE BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]
CASE: forged | mujoco | lockstep_equals_simulate | observer | mixed_dof | sweep_dds | topology_change | two_runs | late_follower | killed_service | bad_samples | realtime | faults
"""
import csv
import json
import os
import random
import re
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import run_facts  # noqa: E402

case, bindir, src, work = sys.argv[1:5]
# The layout of `armada run` (the default: every service in one process).
processes = sys.argv[sys.argv.index("--processes") + 1] if "--processes" in sys.argv else "single"
armada = os.path.join(bindir, "armada")
paper = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
os.makedirs(work, exist_ok=True)
failures = []
# docs/architecture.md, "Time modes": over the last 2 s a realtime run's tracking error is
# within 5 mm of simulate's. The realtime case holds the run to that claim.
REALTIME_TAIL_S, REALTIME_TAIL_TOLERANCE_M = 2.0, 5e-3
REALTIME_TRACKS_M = 1e-2  # ... and it tracks: |e| below 1 cm over that tail


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)


def simulate(duration, out, scenario=paper):
    r = subprocess.run([armada, "simulate", scenario, "--duration", str(duration), "--out", out], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return open(os.path.join(out, "trajectory.csv")).read()


def run(out, *extra, timeout=300, scenario=paper):
    return subprocess.run([armada, "run", scenario, "--out", out, "--no-progress", "--force", "--processes", processes, *extra], capture_output=True, text=True,
                          timeout=timeout)


class Services:
    """Starts the services by hand, as a user on several terminals would."""

    def __init__(self, name, duration, extra=()):
        self.dir = os.path.join(work, name)
        os.makedirs(os.path.join(self.dir, "logs"), exist_ok=True)
        self.run_id = random.SystemRandom().randrange(1, 2**62)
        self.domain = 1 + self.run_id % 99
        self.partition = f"armada-test-{self.run_id}"
        self.common = ["--scenario", paper, "--run-id", str(self.run_id), "--domain", str(self.domain), "--partition",
                       self.partition, "--duration", str(duration), *extra]
        self.procs = {}

    def start(self, name, *args):
        exe = os.path.join(bindir, "armada-" + name.split("-")[0])
        log = open(os.path.join(self.dir, "logs", name + ".log"), "w")
        self.procs[name] = subprocess.Popen([exe, *self.common, *args], stdout=log, stderr=subprocess.STDOUT)

    def start_all(self, skip=()):
        for sv in catalog_services():
            name = sv["name"]
            args = ["--out", self.dir] if name == "logger" else ["--id", name.split("-")[1]] if "-" in name else []
            if name not in skip:
                self.start(name, *args)

    def log(self, name):
        return open(os.path.join(self.dir, "logs", name + ".log")).read()

    def wait_logger(self, timeout):
        return self.procs["logger"].wait(timeout=timeout)

    def stop(self):
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in self.procs.values():
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()


def catalog_services(scenario=paper):
    """The services of a run of `scenario` (armada catalog), without the orchestrator
    (`armada run` itself)."""
    c = subprocess.run([armada, "catalog", scenario, "--json"], capture_output=True, text=True, check=True)
    return [sv for sv in json.loads(c.stdout)["services"] if sv["name"] != "orchestrator"]


def leader_informed(scenario):
    """Followers that receive the leader's state (b_i > 0), as `armada validate` lists them."""
    v = subprocess.run([armada, "validate", scenario], capture_output=True, text=True, check=True)
    return {int(m) for m in re.findall(r"^  (\d+) <- leader: ", v.stdout, re.M)}


def rows(text):
    return list(csv.DictReader(text.splitlines()))


if case == "lockstep_equals_simulate":
    out = os.path.join(work, "run")
    r = run(out, "--mode", "lockstep", "--duration", "4")
    check(r.returncode == 0, "armada run exits 0: " + r.stderr[-500:])
    ref = simulate(4, os.path.join(work, "sim"))
    check(open(os.path.join(out, "trajectory.csv")).read() == ref, "lockstep trajectory.csv is byte-identical to simulate")
    s = json.load(open(os.path.join(out, "summary.json")))
    s2 = json.load(open(os.path.join(work, "sim", "summary.json")))
    check(s["followers"] == s2["followers"] and s["initial"] == s2["initial"], "summary.json followers and initial agree")
    facts = run_facts(s)
    # A DDS run records steps 0..K: K + 1 of them.
    check(s["run"]["mode"] == "dds-lockstep" and s["run"]["steps"] == facts.steps + 1, f"summary run: mode and steps ({facts.steps} + 1)")
    logs = sorted(os.listdir(os.path.join(out, "logs")))
    want = sorted(sv["name"] + ".log" for sv in catalog_services())
    check(logs == want, f"one log per service of the catalog: {logs}")

elif case == "observer":
    # The distributed leader observer over DDS: followers 3 and 4 (b_i = 0) never get a
    # leader sample, every follower tracks on its own estimate, and the run equals
    # simulate byte for byte (so the in-process 10% check against full information holds).
    sc = os.path.join(src, "deploy/scenarios/paper-example-4.1-observer.yaml")
    out = os.path.join(work, "obs")
    r = run(out, "--duration", "4", scenario=sc)
    check(r.returncode == 0, "observer run exits 0: " + r.stderr[-500:])
    ref = simulate(4, os.path.join(work, "obs-sim"), scenario=sc)
    check(open(os.path.join(out, "trajectory.csv")).read() == ref, "observer lockstep trajectory.csv is byte-identical to simulate")
    csvdir = os.path.join(work, "obs-csv")
    e = subprocess.run([armada, "export", os.path.join(out, "run.mcap"), "--csv", csvdir], capture_output=True, text=True)
    check(e.returncode == 0, "export of the observer run: " + e.stderr[-300:])
    got = {}
    for row in csv.DictReader(open(os.path.join(csvdir, "ServiceEvent.csv"))):
        if row["kind"] == "stopped" and "leader samples" in row["text"]:
            got[int(row["id"])] = int(float(row["value"]))
    facts = run_facts(json.load(open(os.path.join(out, "summary.json"))))
    informed = leader_informed(sc)
    want = {i: facts.steps + 1 if i in informed else 0 for i in range(1, facts.followers + 1)}
    check(informed and len(informed) < facts.followers and got == want,
          f"leader samples received per follower: {got}, want {want} (only the b_i > 0 followers {sorted(informed)})")
    for i in range(1, facts.followers + 1):
        n = sum(1 for _ in open(os.path.join(csvdir, f"LeaderEstimate_{i}.csv"))) - 1
        check(n == facts.steps + 1, f"follower {i} published its leader estimate at every step ({n})")
elif case == "sweep_dds":
    # armada sweep --dds runs every cell over DDS (lockstep); its table equals the
    # in-process sweep's byte for byte.
    grid = ["--delay", "0,0.02", "--loss", "0,0.2", "--duration", "2"]
    outs = {}
    for name, extra in (("dds", ["--dds"]), ("inproc", [])):
        outs[name] = os.path.join(work, "sweep-" + name)
        r = subprocess.run([armada, "sweep", paper, *grid, "--out", outs[name], *extra], capture_output=True, text=True, timeout=600)
        check(r.returncode == 0, f"armada sweep {' '.join(extra)} exits 0: " + r.stderr[-300:])
    a, b = (open(os.path.join(outs[n], "sweep.csv")).read() for n in ("dds", "inproc"))
    check(a == b and a.count("\n") == 17, "the sweep over DDS equals the in-process sweep byte for byte (4 cells x 4 followers)")
    if a != b:  # say which cells differ and what their runs reported
        for cell in sorted(os.listdir(os.path.join(outs["dds"], "cells"))):
            sm = json.load(open(os.path.join(outs["dds"], "cells", cell, "summary.json")))
            print(cell, [f["rms_e_last10"] for f in sm["followers"]], sm.get("incidents"), sm["run"])
    check(os.path.exists(os.path.join(outs["dds"], "cells", "delay-0.02-loss-0.2", "summary.json")), "each DDS cell keeps its run folder")
elif case == "mixed_dof":
    sc = os.path.join(src, "deploy/scenarios/mixed-dof.yaml")
    out = os.path.join(work, "mixed")
    r = run(out, "--duration", "6", "--no-report", scenario=sc)
    check(r.returncode == 0, "mixed 2-/3-link run exits 0: " + r.stderr[-500:])
    ref = simulate(6, os.path.join(work, "mixed-sim"), scenario=sc)
    check(open(os.path.join(out, "trajectory.csv")).read() == ref, "mixed-DOF lockstep trajectory.csv is byte-identical to simulate")
    fol = json.load(open(os.path.join(out, "summary.json")))["followers"]
    check(all(not f["diverged"] for f in fol), "no follower diverges")
elif case == "mujoco":
    # MuJoCo plants (the paper's example, known parameters) over DDS: the plant service
    # integrates with MuJoCo, and lockstep equals simulate byte for byte.
    sc = os.path.join(src, "deploy/scenarios/paper-example-4.1-mujoco.yaml")
    out = os.path.join(work, "mujoco")
    r = run(out, "--duration", "2", "--no-report", scenario=sc)
    check(r.returncode == 0, "the MuJoCo run exits 0: " + r.stderr[-500:])
    ref = simulate(2, os.path.join(work, "mujoco-sim"), scenario=sc)
    check(open(os.path.join(out, "trajectory.csv")).read() == ref, "MuJoCo plants: lockstep trajectory.csv is byte-identical to simulate")
    check(all("engine mujoco" in open(os.path.join(out, "logs", f"plant-{i}.log")).read() for i in range(1, 5)),
          "every plant service integrates with MuJoCo (its start event says so)")
elif case == "topology_change":
    scen = os.path.join(src, "tests/scenarios/topology-change.yaml")
    out = os.path.join(work, "run")
    r = run(out, "--mode", "lockstep", scenario=scen)
    check(r.returncode == 0, "armada run exits 0: " + r.stderr[-500:])
    ref = simulate(3, os.path.join(work, "sim"), scenario=scen)
    check(open(os.path.join(out, "trajectory.csv")).read() == ref,
          "with a topology change at t = 1 s, lockstep equals simulate byte for byte")
    change_at = float(re.search(r"^  changes:.*\n    - at: (\S+)", open(scen).read(), re.M).group(1))
    step = run_facts(json.load(open(os.path.join(out, "summary.json")))).step
    log = open(os.path.join(out, "logs", "follower-2.log")).read()
    check(f"neighbour list version 2 (from step {round(change_at / step)})" in log,
          f"follower 2 got version 2 of its neighbour list, from the change at t = {change_at} s")

elif case == "two_runs":
    ref = simulate(3, os.path.join(work, "sim"))
    outs = [os.path.join(work, f"run{k}") for k in (1, 2)]
    procs = [subprocess.Popen([armada, "run", paper, "--out", o, "--duration", "3", "--no-progress", "--force", "--processes", processes],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for o in outs]
    for k, p in enumerate(procs):
        _, err = p.communicate(timeout=300)
        check(p.returncode == 0, f"run {k + 1} exits 0: {err[-300:]}")
    for k, o in enumerate(outs):
        check(open(os.path.join(o, "trajectory.csv")).read() == ref, f"run {k + 1} equals simulate while the other runs")

elif case == "late_follower":
    ref = simulate(2, os.path.join(work, "sim"))
    s = Services("late", 2)
    s.start_all(skip=("follower-3",))
    time.sleep(3)
    check(s.procs["logger"].poll() is None, "the run waits for the missing follower")
    s.start("follower-3", "--id", "3")
    rc = s.wait_logger(120)
    s.stop()
    check(rc == 0, "the logger completes once the late follower joined")
    check("neighbour list version 1" in s.log("follower-3"), "the late follower got its neighbour list from the durable topic")
    check(open(os.path.join(s.dir, "trajectory.csv")).read() == ref, "the run with a late follower equals simulate")

elif case == "killed_service":
    s = Services("kill", 30, ("--lease", "1"))
    s.start_all()
    time.sleep(4)
    check(s.procs["plant-2"].poll() is None, "plant 2 is running")
    s.procs["plant-2"].send_signal(signal.SIGKILL)
    killed_at = time.time()
    deadline = killed_at + 15
    seen = False
    while time.time() < deadline and not seen:
        time.sleep(0.2)
        seen = "lost liveliness" in s.log("follower-2") and "lost liveliness" in s.log("logger")
    check(seen, f"follower 2 and the logger report plant 2's lost liveliness ({time.time() - killed_at:.1f} s after SIGKILL)")
    time.sleep(2.5)
    check("still waiting" in s.log("follower-2"), "follower 2 reports what it is waiting for")
    alive = [n for n, p in s.procs.items() if n != "plant-2" and p.poll() is not None]
    check(not alive, f"every other service keeps running (exited: {alive})")
    s.stop()
    codes = {n: p.returncode for n, p in s.procs.items()}
    # plant 2 was killed (-9); the logger says the run is incomplete (3); the rest exit 0.
    check(all(c == (-9 if n == "plant-2" else 3 if n == "logger" else 0) for n, c in codes.items()),
          f"services exit cleanly on SIGTERM: {codes}")

elif case == "forged":
    # Tampered transport. Random datagrams and "RTPS" + garbage on the run's ports change
    # nothing: the run is exact and equals simulate. HEARTBEATs forged in the name of the
    # run's writers make readers skip the real samples: the lockstep run loses inputs and
    # must say so: exit 3, summary.json run.exact false with the reasons.
    text = open(paper).read().replace("  duration: 60\n", "  duration: 6\n  lockstep_timeout: 1\n")
    scen = os.path.join(work, "forged.yaml")
    open(scen, "w").write(text)
    ref = simulate(6, os.path.join(work, "sim"), scenario=scen)
    forge = os.path.join(bindir, "armada_forge")
    for label, modes in (("noise", ["garbage", "rtps-garbage"]), ("heartbeats", ["heartbeat"])):
        out = os.path.join(work, label)
        p = subprocess.Popen([armada, "run", scen, "--out", out, "--no-progress", "--no-report", "--force", "--processes", "per-service"],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        first = p.stdout.readline()
        m = re.search(r"on domain (\d+), partition (\S+), mode", first)
        check(m is not None, f"{label}: the run announces its domain and partition ({first.strip()})")
        domain, partition = m.group(1), m.group(2).rstrip(",")
        for mode in modes:
            f = subprocess.run([forge, "--domain", domain, "--partition", partition, "--mode", mode, "--seconds", "2"],
                               capture_output=True, text=True, timeout=60)
            check(f.returncode == 0, f"{label}: armada_forge --mode {mode}: {f.stdout.strip()} {f.stderr.strip()}")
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

elif case == "bad_samples":
    ref = simulate(20, os.path.join(work, "sim"))
    s = Services("bad", 20)
    s.start_all()
    time.sleep(2)
    inj = subprocess.run([os.path.join(bindir, "armada_inject"), "--domain", str(s.domain), "--partition", s.partition,
                          "--run-id", str(s.run_id), "--id", "1", "--dof", "3"], capture_output=True, text=True, timeout=60)
    check(inj.returncode == 0, "the injector published its samples: " + inj.stderr)
    rc = s.wait_logger(300)
    s.stop()
    # A sample of a step that came before (step_backwards) means a second writer on the
    # stream: the run completes but cannot claim to be exact (logger exit 5, run.exact false).
    check(rc == 5, f"the run completes and says it is not exact (logger exit {rc})")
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
    e = subprocess.run([armada, "export", os.path.join(s.dir, "run.mcap"), "--csv", csvdir], capture_output=True, text=True)
    check(e.returncode == 0, "armada export reads the run: " + e.stderr[-300:])
    events = list(csv.DictReader(open(os.path.join(csvdir, "ServiceEvent.csv")))) if e.returncode == 0 else []
    pattern = re.compile(r"rejected joint sample from sender (\d+) \(step (\d+), run (\d+)\): (\w+) \(count (\d+)\)")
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
                                       and int(ev["run_id"]) == s.run_id and m.group(5) == "1" for ev, m in got)
            check(ok, f"{who}: one warning ServiceEvent for the {reason} sample (run {run_id}, sender {sender}, step {step}): "
                      f"{[{k: ev[k] for k in ('kind', 'id', 'related_id', 'step', 'text')} for ev, _ in got] or 'none'}")
            check(counts.get(who, {}).get(reason) == 1, f"{who}: summary.json counts 1 {reason} sample ({counts.get(who)})")
    check(open(os.path.join(s.dir, "trajectory.csv")).read() == ref, "bad samples change nothing: the run equals simulate")

elif case == "faults":
    # Example 4.1 with 50 ms delay and 30% Bernoulli loss on every neighbour link: two
    # lockstep runs over DDS are identical, identical to simulate with the same faults, and
    # drop what the seed says; another fault seed gives another run.
    lossy = os.path.join(src, "deploy/scenarios/paper-example-4.1-lossy.yaml")
    T = 5
    sim = simulate(T, os.path.join(work, "sim"), scenario=lossy)
    outs = []
    for name in ("a", "b"):
        out = os.path.join(work, name)
        r = run(out, "--mode", "lockstep", "--duration", str(T), "--no-report", scenario=lossy)
        check(r.returncode == 0, f"lossy lockstep run {name} exits 0: " + r.stderr[-500:])
        outs.append(out)
    a, b = (open(os.path.join(o, "trajectory.csv")).read() for o in outs)
    check(a == b, "two lockstep runs with the same faults are byte-identical")
    check(a == sim, "lockstep over DDS equals simulate with the same faults, byte for byte")
    sa = json.load(open(os.path.join(outs[0], "summary.json")))["faults"]
    ss = json.load(open(os.path.join(work, "sim", "summary.json")))["faults"]
    check(sa["links"] == ss["links"], "per-link fault counts over DDS equal simulate's")
    nb = [l for l in sa["links"] if not l["link"].startswith("leader")]
    sent, dropped = sum(l["sent"] for l in nb), sum(l["dropped"] for l in nb)
    sigma = (sent * 0.3 * 0.7) ** 0.5
    check(abs(dropped - 0.3 * sent) < 5 * sigma, f"dropped {dropped} of {sent} neighbour samples: 30% within 5 sigma")
    check(all(l["max_delay_steps"] == 50 and l["mean_delay_steps"] == 50.0 for l in nb), "every delivered sample is 50 steps late")
    check(all(l["dropped"] == 0 for l in sa["links"] if l["link"].startswith("leader")), "leader links untouched")
    # Every drop and delay is recorded next to the data: the LinkFaultLog topic of run.mcap.
    csvdir = os.path.join(work, "a-csv")
    e = subprocess.run([armada, "export", os.path.join(outs[0], "run.mcap"), "--csv", csvdir], capture_output=True, text=True)
    check(e.returncode == 0, "armada export reads the lossy run: " + e.stderr[-300:])
    fates = {}
    for row in csv.DictReader(open(os.path.join(csvdir, "LinkFaultLog.csv"))):
        key = f"{row['from_id']}->{row['id']}"
        fates.setdefault(key, {"lost": 0, "delayed": 0, "cut": 0})[row["fate"]] += 1
        if row["fate"] == "delayed" and row["delay_steps"] != "50":
            check(False, f"a delayed sample is logged 50 steps late, got {row}")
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
elif case == "realtime":
    # The known-parameters preset converges, so a late torque now and then shows as a small
    # deviation instead of being amplified as in the adaptive run (see docs/architecture.md, "Time modes").
    known = os.path.join(src, "deploy/scenarios/paper-example-4.1-known-parameters.yaml")
    out = os.path.join(work, "rt")
    r = run(out, "--mode", "realtime", "--rtf", "1", "--duration", "12", scenario=known)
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
else:
    sys.exit(f"unknown case {case}")

print(f"{len(failures)} failed" if failures else "all checks passed")
sys.exit(1 if failures else 0)

#!/usr/bin/env python3
"""Logger throughput and cost. Not a test: it prints figures.

(1) armada-logger against armada_logger_blast, which stands in for every service of
    Example 4.1 and publishes the per-step streams as fast as reliable KEEP_ALL delivery
    lets it (the writer waits when the logger lags, so nothing is lost): samples/s the
    logger records, with and without run.mcap, and the samples missing (must be 0).
(2) Lockstep Example 4.1 with every service its own process, with and without run.mcap
    (`armada run --no-mcap`): the recording's cost on the step time, in the same run.

usage: bench/logger_throughput.py [BUILD_BIN] [BLAST_DURATION_S] [LOCKSTEP_DURATION_S]
"""
import json
import os
import random
import subprocess
import sys
import tempfile

bindir = sys.argv[1] if len(sys.argv) > 1 else "build/bin"
blast_s = float(sys.argv[2]) if len(sys.argv) > 2 else 20.0
lock_s = float(sys.argv[3]) if len(sys.argv) > 3 else 10.0
src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
scenario = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
work = tempfile.mkdtemp(prefix="armada-bench-log-")


def blast(record, batch=False):
    run_id = random.randrange(1, 2**62)
    domain, partition = str(150 + run_id % 50), f"bench-{run_id}"
    out = os.path.join(work, f"blast-{'mcap' if record else 'nomcap'}-{'batch' if batch else 'single'}")
    common = ["--scenario", scenario, "--run-id", str(run_id), "--domain", domain, "--partition", partition]
    logger = subprocess.Popen([os.path.join(bindir, "armada-logger"), *common, "--out", out, "--mode", "lockstep",
                               "--duration", str(blast_s)] + ([] if record else ["--no-mcap"]),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    blaster = subprocess.Popen([os.path.join(bindir, "armada_logger_blast"), *common, "--duration", str(blast_s)] + (["--batch"] if batch else []),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    logger.wait(timeout=600)
    blaster.terminate()
    sent_line = blaster.communicate(timeout=30)[0].strip().splitlines()[0]
    s = json.load(open(os.path.join(out, "summary.json")))
    steps = s["run"]["steps"]
    wall = s["run"]["wall_seconds"]
    n_robots = len(s["followers"])
    per_step = 1 + 3 * n_robots  # leader + joint, end effector, torque per robot
    result = {"steps": steps, "wall": wall, "stream_samples": steps * per_step, "sent": sent_line}
    if record:
        rec = s["recording"]
        stepped = [t for t in rec["topics"] if t["topic"].split("_")[0] in ("LeaderState", "JointState", "EndEffectorState", "TorqueCommand")]
        result["recorded"] = sum(t["recorded"] for t in stepped)
        result["all_recorded"] = rec["messages"]
        result["gaps"] = rec["gaps"]
        result["mcap_bytes"] = os.path.getsize(os.path.join(out, "run.mcap"))
    return result


def lockstep(record):
    out = os.path.join(work, f"run-{'mcap' if record else 'nomcap'}")
    subprocess.run([os.path.join(bindir, "armada"), "run", scenario, "--mode", "lockstep", "--duration", str(lock_s),
                    "--out", out, "--no-progress", "--no-report"] + ([] if record else ["--no-mcap"]),
                   check=True, capture_output=True)
    r = json.load(open(os.path.join(out, "summary.json")))["run"]
    return r["wall_seconds"] / r["steps"] * 1e6


print(f"Logger throughput: Example 4.1's streams ({blast_s:g} s of steps) from one stand-in process, {os.cpu_count()} cores")
runs = [("one sample per datagram, with run.mcap", blast(True)), ("one sample per datagram, no run.mcap", blast(False)),
        ("16 per datagram (batched), with run.mcap", blast(True, True)), ("16 per datagram (batched), no run.mcap", blast(False, True))]
for name, r in runs:
    rate = r["stream_samples"] / r["wall"]
    print(f"  {name:<42} {r['stream_samples']:8d} samples in {r['wall']:6.2f} s: {rate:9.0f} samples/s")
for name, r in runs:
    if "recorded" in r:
        print(f"  {name}: recorded {r['recorded']} of {r['stream_samples']} per-step samples, missing "
              f"{r['stream_samples'] - r['recorded']}, gaps {r['gaps']} ({r['all_recorded']} messages, {r['mcap_bytes'] / 1e6:.1f} MB)")
print(f"Lockstep Example 4.1, {lock_s:g} s, every service its own process")
a, b = lockstep(True), lockstep(False)
print(f"  step with run.mcap: {a:7.1f} us   without: {b:7.1f} us   ratio {a / b:5.3f}")

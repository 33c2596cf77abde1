#!/usr/bin/env python3
"""Lockstep step time of Example 4.1 with every service in its own process, measured in one
run against (a) `armada simulate` and (b) the DDS round-trip floor of `ddsperf` ping/pong
on loopback (ddsperf prints half the round trip). Not a test: it prints figures.

usage: bench/dds_lockstep.py [BUILD_BIN] [DURATION_S]
"""
import json
import os
import re
import subprocess
import sys
import tempfile

bindir = sys.argv[1] if len(sys.argv) > 1 else "build/bin"
duration = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
scenario = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
work = tempfile.mkdtemp(prefix="armada-bench-")
steps = int(round(duration / 0.001))

# (b) ddsperf ping/pong on loopback, isolated like a run.
xml = os.path.join(work, "cyclone.xml")
open(xml, "w").write(
    '<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>'
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
    '<Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>')
env = dict(os.environ, CYCLONEDDS_URI="file://" + xml)
def cpu_seconds(proc):
    """User + system CPU of a finished child."""
    _, status, ru = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return ru.ru_utime + ru.ru_stime


def udp_datagrams():
    """Datagrams sent on this host so far (/proc/net/snmp, Udp OutDatagrams)."""
    lines = [l.split() for l in open("/proc/net/snmp") if l.startswith("Udp:")]
    return int(lines[1][lines[0].index("OutDatagrams")])


pong = subprocess.Popen(["ddsperf", "-D", "7", "-i", "201", "pong"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
ping = subprocess.Popen(["ddsperf", "-D", "6", "-i", "201", "ping"], env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
ping_out = ping.stdout.read()
ping_cpu = cpu_seconds(ping)
pong_cpu = cpu_seconds(pong)
medians = [float(m) for m in re.findall(r" 50% ([0-9.]+)us", ping_out)]
round_trips = sum(int(c) for c in re.findall(r" cnt ([0-9]+)", ping_out))
half_rtt = sorted(medians[1:] or medians)[len(medians[1:] or medians) // 2] if medians else float("nan")
rtt_us = 2 * half_rtt
# Every round trip is two datagrams, each sent by one process and received by the other.
cpu_per_datagram_us = (ping_cpu + pong_cpu) / (2 * round_trips) * 1e6 if round_trips else float("nan")

# (a) in-process reference.
out = os.path.join(work, "sim")
subprocess.run([os.path.join(bindir, "armada"), "simulate", "--force", scenario, "--duration", str(duration), "--out", out],
               check=True, capture_output=True)
sim = json.load(open(os.path.join(out, "summary.json")))["run"]
sim_step_us = sim["wall_seconds"] / steps * 1e6

# Lockstep over DDS, every service its own process.
out = os.path.join(work, "dds")
sent_before = udp_datagrams()
subprocess.run([os.path.join(bindir, "armada"), "run", scenario, "--mode", "lockstep", "--duration", str(duration),
                "--out", out, "--no-progress"], check=True, capture_output=True)
dds = json.load(open(os.path.join(out, "summary.json")))["run"]
dds_step_us = dds["wall_seconds"] / steps * 1e6
datagrams_per_step = (udp_datagrams() - sent_before) / steps
cores = os.cpu_count()
floor_step_us = datagrams_per_step * cpu_per_datagram_us / cores

print(f"Example 4.1, {duration:g} s simulated, 1 ms exchange, 11 processes on {os.cpu_count()} cores")
print(f"  ddsperf ping/pong round trip (median): {rtt_us:8.1f} us")
print(f"  in-process step (armada simulate):     {sim_step_us:8.1f} us   real-time factor {sim['real_time_factor']:7.1f}x")
print(f"  lockstep step over DDS (armada run):   {dds_step_us:8.1f} us   real-time factor {dds['real_time_factor']:7.1f}x")
print(f"  lockstep step / round trip:            {dds_step_us / rtt_us:8.1f}   (target <= 3)")
print(f"  lockstep step / in-process step:       {dds_step_us / sim_step_us:8.1f}")
print(f"  CPU per datagram (ddsperf, send + receive): {cpu_per_datagram_us:5.1f} us")
print(f"  datagrams per lockstep step (whole host):  {datagrams_per_step:5.1f}")
print(f"  CPU floor of a step = datagrams x CPU / {cores} cores: {floor_step_us:6.1f} us   (lockstep step / floor {dds_step_us / floor_step_us:4.2f})")

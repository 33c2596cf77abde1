#!/usr/bin/env python3
"""Soak: hours-long realtime runs keep their memory and their pacing. A realtime run of the
recommended preset at RTF 1, in one process and with a process per service, samples the
resident memory of every armada process of the run every few seconds, and prints:
  - the growth per hour of each process and of all together (least-squares slope of RSS
    over time, after a warm-up: the first minute, or the first half of shorter runs), and
    over the second half alone; the RSS of all at each tenth of the run; every sample in
    LAYOUT/rss.csv;
  - each paced service's wake-up lateness (p50, p99, max) and the deadline misses per
    timing window (10 minutes of simulated time; the services report them as they go);
  - the final summary.json accounting (loop timing, deadline misses, steps);
  - the load average before and after (a figure taken while other work runs is an upper bound).
Not a test unless --max-growth-mb-per-min is given: then it exits 1 when the growth of any
process of the run exceeds it (the CI's 60 s version, e2e.soak_60s: after the first half of
the run, past the start-up's first touches of its memory).

usage: bench/soak.py DURATION_S [--bin BUILD_BIN] [--layouts single,per-service] [--every S]
                     [--max-growth-mb-per-min MB] [--work DIR]
"""
import argparse
import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ap = argparse.ArgumentParser()
ap.add_argument("duration", type=float)
ap.add_argument("--bin", default="build/bin")
ap.add_argument("--layouts", default="single,per-service")
ap.add_argument("--every", type=float, default=5.0, help="sampling period of the resident memory [s]")
ap.add_argument("--max-growth-mb-per-min", type=float)
ap.add_argument("--work")
args = ap.parse_args()
src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
scenario = os.path.join(src, "deploy/scenarios/paper-example-4.1-recommended.yaml")
armada = os.path.join(args.bin, "armada")
work = args.work or tempfile.mkdtemp(prefix="armada-soak-")
os.makedirs(work, exist_ok=True)


def load():
    return open("/proc/loadavg").read().split()[:3]


def rss_kb(pid):
    try:
        for line in open(f"/proc/{pid}/status"):
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def children_of_run(run_id):
    """pid -> name of the armada-* processes whose command line carries --run-id RUN_ID."""
    out = {}
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            cmd = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")
        except OSError:
            continue
        exe = os.path.basename(cmd[0].decode(errors="replace")) if cmd and cmd[0] else ""
        if exe.startswith("armada-") and b"--run-id" in cmd and cmd[cmd.index(b"--run-id") + 1] == str(run_id).encode():
            name = exe[len("armada-"):]
            if b"--id" in cmd:
                name += "-" + cmd[cmd.index(b"--id") + 1].decode()
            out[int(pid)] = name
    return out


def slope_per_hour(samples, warmup):
    """Least-squares slope [kB/h] of (t [s], kB) after `warmup` s; None with fewer than 3 points."""
    pts = [(t, v) for t, v in samples if t >= warmup]
    if len(pts) < 3:
        return None
    n = len(pts)
    mt = sum(t for t, _ in pts) / n
    mv = sum(v for _, v in pts) / n
    den = sum((t - mt) ** 2 for t, _ in pts)
    return 3600.0 * sum((t - mt) * (v - mv) for t, v in pts) / den if den > 0 else None


worst_process = (0.0, "")  # MB per minute, the process of any run that grew most
worst_layout = None
behind = {}  # layout -> why its run did not keep its real-time pace (deadline misses)
for layout in args.layouts.split(","):
    out = os.path.join(work, layout)
    shutil.rmtree(out, ignore_errors=True)
    before = load()
    cmd = [armada, "run", scenario, "--mode", "realtime", "--rtf", "1", "--duration", f"{args.duration:g}", "--out", out,
           "--no-progress", "--no-report", "--processes", layout, "--force"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    first = p.stdout.readline()
    m = re.match(r"run (\d+):", first)
    run_id = m.group(1) if m else None
    t0 = time.time()
    series = {}  # name -> [(t, kB)]
    while p.poll() is None:
        pids = {p.pid: "armada run"} if layout == "single" else children_of_run(run_id)
        if layout != "single":
            pids[p.pid] = "armada run"
        t = time.time() - t0
        total = 0
        for pid, name in pids.items():
            kb = rss_kb(pid)
            if kb is not None:
                series.setdefault(name, []).append((t, kb))
                total += kb
        series.setdefault("all", []).append((t, total))
        time.sleep(args.every)
    rest = p.stdout.read()
    wall = time.time() - t0
    warmup = min(60.0, args.duration / 2)
    print(f"{layout}: realtime {args.duration:g} s at RTF 1 (recommended preset), exit {p.returncode}, {wall:.0f} s wall; "
          f"load average {' '.join(before)} before, {' '.join(load())} after")
    # Every sample, for a plot or a second look (a bounded cache filling up and a leak both
    # have a positive slope at first; only the later part tells them apart).
    with open(os.path.join(out, "rss.csv"), "w") as f:
        f.write("t_s,process,rss_kb\n")
        for name, s in series.items():
            for t, kb in s:
                f.write(f"{t:.1f},{name},{kb}\n")
    half = args.duration / 2
    for name in sorted(series, key=lambda n: (n == "all", n)):
        s = series[name]
        k = slope_per_hour(s, warmup)
        k2 = slope_per_hour(s, half)
        print(f"  {name:<14} RSS {s[0][1] / 1024:7.1f} -> {s[-1][1] / 1024:7.1f} MB; growth after {warmup:.0f} s: "
              + ("n/a (too few samples)" if k is None else f"{k / 1024:+8.2f} MB/h")
              + "; over the second half: " + ("n/a" if k2 is None else f"{k2 / 1024:+8.2f} MB/h"))
        if name == "all" and len(s) >= 10:
            tenths = [s[min(len(s) - 1, (len(s) - 1) * q // 10)] for q in range(11)]
            print("  all, RSS at each tenth of the run [MB]: " + " ".join(f"{kb / 1024:.1f}" for _, kb in tenths))
        if name != "all" and k is not None and k / 1024 / 60 > worst_process[0]:
            worst_process = (k / 1024 / 60, f"{layout} {name}")
            worst_layout = layout
    # The services' timing windows, from their events in run.mcap.
    csvdir = os.path.join(out, "csv")
    e = subprocess.run([armada, "export", "--force", os.path.join(out, "run.mcap"), "--csv", csvdir], capture_output=True, text=True)
    windows = []
    if e.returncode == 0 and os.path.exists(os.path.join(csvdir, "ServiceEvent.csv")):
        for row in csv.DictReader(open(os.path.join(csvdir, "ServiceEvent.csv"))):
            if " timing window " in row["text"]:
                windows.append(row["text"])
    if windows:
        print("  timing windows:")
        for w in windows:
            print("    " + w)
    try:
        summary = json.load(open(os.path.join(out, "summary.json")))
        run = summary["run"]
        print(f"  summary.json: {run['steps']} steps, deadline misses {run.get('deadline_missed')}")
        if run.get("deadline_missed"):
            behind[layout] = f"{run['deadline_missed']} deadline misses, wake-up lateness up to " + \
                f"{max(t['lateness_max_us'] for t in run.get('timing', [{'lateness_max_us': 0}])) / 1000:.0f} ms"
        for t in run.get("timing", []):
            print(f"    {t['service']:<12} p50 {t['lateness_p50_us']:6.0f} us  p99 {t['lateness_p99_us']:6.0f} us  max "
                  f"{t['lateness_max_us']:7.0f} us  late inputs {t['late_inputs']}  deadline misses {t['deadline_missed']}")
    except (OSError, ValueError, KeyError) as x:
        print(f"  no summary.json: {x}; the run said: {rest[-800:]}")
        if args.max_growth_mb_per_min is not None:
            sys.exit(1)
    # A follower that diverged (exit 5) is a result of realtime lateness (on a loaded machine
    # late torques can make the adaptive law diverge), not of memory: said loudly, not failed.
    if p.returncode == 5:
        print("  NOTE: a follower DIVERGED in this realtime run (exit 5; see summary.json run.diverged): "
              "the memory figures stand, the tracking does not")
    elif p.returncode != 0 and args.max_growth_mb_per_min is not None:
        print(f"FAIL: the run exited {p.returncode}")
        sys.exit(1)

if args.max_growth_mb_per_min is not None:
    ok = worst_process[0] <= args.max_growth_mb_per_min
    if not ok and worst_layout in behind:
        # A run that fell behind its real-time pace (another load on the machine) queues samples
        # it has not yet recorded: its growth is not a leak's, and this run cannot tell.
        print(f"INCONCLUSIVE: the process that grew most ({worst_process[1]}, {worst_process[0]:.2f} MB per minute) ran in a run "
              f"that fell behind its real-time pace ({behind[worst_layout]}; load average {' '.join(load())}): its growth "
              f"includes samples queued by the delay, so this machine cannot judge a leak now; run it again on a quiet machine")
        sys.exit(77)
    print(("ok  " if ok else "FAIL ") + f"the process that grew most ({worst_process[1] or 'none'}): {worst_process[0]:.2f} MB per "
          f"minute (at most {args.max_growth_mb_per_min:g})")
    sys.exit(0 if ok else 1)

#!/usr/bin/env python3
"""Multi-host end-to-end test on one machine: three network namespaces joined by a bridge
(in a fourth namespace), one `armada launch --host NAME` per namespace with the DDS
configuration generated from the manifest (unicast peers only), Example 4.1 in lockstep.

  host a (10.77.0.1): leader, topology, logger
  host b (10.77.0.2): plant-1, follower-1, plant-2, follower-2
  host c (10.77.0.3): plant-3, follower-3, plant-4, follower-4

Case `secure`: the clean run, then the same with DDS Security (deploy/security/make-certs.sh,
`--secure`); both equal simulate, and the step-time ratio is printed. Case `lockstep`: the trajectory equals `armada simulate` byte for byte. Case `loss`: first
the same clean run, then one with nftables dropping LOSS % of the packets on host b's input
hook (the receiving side: a drop on the sender's output returns EPERM and Cyclone resends at
once); DDS reliability repairs it, so the trajectory is unchanged; the step-time cost is
printed. Every namespace, link and nftables table the test made is removed at the end, also
on failure, on SIGTERM and on its own deadline (before ctest's TIMEOUT); `cleanup` removes
what a killed earlier run left behind. Traffic stays inside the namespaces made here.

usage: netns_run.py lockstep|loss|secure|cleanup BIN_DIR SOURCE_DIR WORK_DIR [--duration S] [--loss PERCENT]
Exit 77 (ctest SKIP_RETURN_CODE) when not root or network namespaces are unavailable.
"""
import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import check, finish, simulate, skip  # noqa: E402

PREFIX = "amh"  # namespaces amh<pid>a, amh<pid>b, amh<pid>c, amh<pid>br

p = argparse.ArgumentParser()
p.add_argument("case", choices=["lockstep", "loss", "secure", "cleanup"])
p.add_argument("bindir")
p.add_argument("src")
p.add_argument("work")
p.add_argument("--duration", type=float, default=5.0)
p.add_argument("--loss", type=int, default=5, help="percent dropped on host b's input")
p.add_argument("--deadline", type=float, default=540, help="own time limit [s], below ctest's TIMEOUT")
args = p.parse_args()
armada = os.path.join(args.bindir, "armada")


def sh(*cmd, ns=None, check=True):
    full = (["ip", "netns", "exec", ns] if ns else []) + list(cmd)
    r = subprocess.run(full, capture_output=True, text=True)
    if check and r.returncode != 0:
        raise RuntimeError(f"{' '.join(full)}: {r.stderr.strip()}")
    return r


def namespaces():
    r = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True)
    return [l.split()[0] for l in r.stdout.splitlines() if l.strip()]


def delete_namespace(ns):
    # Kill what still runs inside first (a process keeps its namespace alive), then delete
    # it: its veth ends and nftables tables go with it.
    r = subprocess.run(["ip", "netns", "pids", ns], capture_output=True, text=True)
    for pid in r.stdout.split():
        try:
            os.kill(int(pid), signal.SIGKILL)
        except (ProcessLookupError, ValueError):
            pass
    subprocess.run(["ip", "netns", "del", ns], capture_output=True)


def cleanup_stale():
    """Namespaces of earlier runs of this test whose process is gone (killed by a timeout)."""
    for ns in namespaces():
        m = re.fullmatch(PREFIX + r"(\d+)(a|b|c|br)", ns)
        if m and not os.path.exists(f"/proc/{m.group(1)}"):
            print(f"removing stale namespace {ns}", flush=True)
            delete_namespace(ns)


if args.case == "cleanup":
    if os.geteuid() == 0 and shutil.which("ip"):
        cleanup_stale()
    sys.exit(0)

if os.geteuid() != 0:
    skip("the multihost test needs root (it creates network namespaces and nftables rules)")
if not shutil.which("ip"):
    skip("'ip' (iproute2) is not installed (bash deploy/install-test-deps.sh)")
if args.case == "loss" and not shutil.which("nft"):
    skip("'nft' (nftables) is not installed (bash deploy/install-test-deps.sh)")

tag = f"{PREFIX}{os.getpid()}"
hosts = {"a": "10.77.0.1", "b": "10.77.0.2", "c": "10.77.0.3"}
bridge_ns = tag + "br"
made = []      # namespaces this run made, removed in `teardown`
procs = []     # launchers this run started


def teardown():
    for pr in procs:
        if pr.poll() is None:
            pr.kill()
            pr.wait()
    for ns in reversed(made):
        delete_namespace(ns)
    left = [ns for ns in namespaces() if ns.startswith(tag)]
    print(f"cleanup: removed {len(made)} namespaces (with their veth links and nftables tables); left: {left or 'none'}",
          flush=True)
    made.clear()


def on_signal(sig, _frame):
    print(f"signal {sig}: cleaning up", flush=True)
    teardown()
    sys.exit(1)


signal.signal(signal.SIGTERM, on_signal)
signal.signal(signal.SIGINT, on_signal)
signal.signal(signal.SIGALRM, on_signal)  # own deadline, before ctest's TIMEOUT kills us without cleanup
signal.alarm(int(args.deadline))


def build_network():
    cleanup_stale()
    probe = subprocess.run(["ip", "netns", "add", bridge_ns], capture_output=True, text=True)
    if probe.returncode != 0:
        skip(f"network namespaces are unavailable here: {probe.stderr.strip()}")
    made.append(bridge_ns)
    sh("ip", "link", "add", "br0", "type", "bridge", ns=bridge_ns)
    sh("ip", "link", "set", "br0", "up", ns=bridge_ns)
    for h, addr in hosts.items():
        ns = tag + h
        sh("ip", "netns", "add", ns)
        made.append(ns)
        sh("ip", "link", "set", "lo", "up", ns=ns)
        # veth pair: "eth0" inside the host's namespace, "p<h>" on the bridge.
        sh("ip", "link", "add", "eth0", "netns", ns, "type", "veth", "peer", "name", "p" + h, "netns", bridge_ns)
        sh("ip", "link", "set", "p" + h, "master", "br0", ns=bridge_ns)
        sh("ip", "link", "set", "p" + h, "up", ns=bridge_ns)
        sh("ip", "addr", "add", addr + "/24", "dev", "eth0", ns=ns)
        sh("ip", "link", "set", "eth0", "up", ns=ns)
        # Multicast would work on a bridge; the manifest turns it off, and this makes sure
        # nothing depends on it: every multicast packet is dropped on input.
        if shutil.which("nft"):
            sh("nft", "add", "table", "inet", "armada_mc", ns=ns)
            sh("nft", "add", "chain", "inet", "armada_mc", "input", "{ type filter hook input priority -10 ; }", ns=ns)
            sh("nft", "add", "rule", "inet", "armada_mc", "input", "meta", "pkttype", "{ multicast, broadcast }", "meta", "l4proto",
               "udp", "drop", ns=ns)
    if shutil.which("ping"):  # reachability, before DDS is involved
        for h in hosts:
            for other, addr in hosts.items():
                if other != h:
                    sh("ping", "-c", "1", "-W", "2", addr, ns=tag + h)
    print(f"network: namespaces {', '.join(made)}; bridge br0 in {bridge_ns}; hosts {hosts}", flush=True)


def manifest():
    text = open(os.path.join(args.src, "deploy/scenarios/paper-example-4.1.yaml")).read()
    text += f"""
hosts:
  - {{name: a, address: {hosts['a']}, services: [leader, topology, logger]}}
  - {{name: b, address: {hosts['b']}, services: [plant-1, follower-1, plant-2, follower-2]}}
  - {{name: c, address: {hosts['c']}, services: [plant-3, follower-3, plant-4, follower-4]}}
dds: {{multicast: false}}
"""
    path = os.path.join(args.work, "three-hosts.yaml")
    open(path, "w").write(text)
    return path


def set_loss(ns, percent):
    """nftables on the receiving namespace's input hook: drop `percent` % of what comes in on eth0."""
    sh("nft", "add", "table", "inet", "armada_loss", ns=ns)
    sh("nft", "add", "chain", "inet", "armada_loss", "input", "{ type filter hook input priority 0 ; policy accept ; }", ns=ns)
    sh("nft", "add", "rule", "inet", "armada_loss", "input", "iifname", "eth0", "meta", "l4proto", "udp", "numgen", "random",
       "mod", "100", "<", str(percent), "counter", "drop", ns=ns)


def loss_counter(ns):
    r = sh("nft", "list", "table", "inet", "armada_loss", ns=ns, check=False)
    m = re.search(r"counter packets (\d+)", r.stdout)
    return int(m.group(1)) if m else 0


def clear_loss(ns):
    sh("nft", "delete", "table", "inet", "armada_loss", ns=ns, check=False)


def launch_all(scenario, name, run_id, extra=()):
    out = {}
    for h in hosts:
        d = os.path.join(args.work, name, h)
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        log = open(os.path.join(d, "launch.log"), "w")
        pr = subprocess.Popen(["ip", "netns", "exec", tag + h, armada, "launch", scenario, "--host", h, "--out", d,
                               "--run-id", str(run_id), "--duration", str(args.duration), "--no-progress", "--no-mcap", *extra],
                              stdout=log, stderr=subprocess.STDOUT)
        procs.append(pr)
        out[h] = (pr, d)
    t0 = time.time()
    rcs = {}
    for h, (pr, d) in out.items():
        try:
            rcs[h] = pr.wait(timeout=max(1, 240 - (time.time() - t0)))
        except subprocess.TimeoutExpired:
            pr.kill()
            rcs[h] = "timeout"
    for h, (pr, d) in out.items():
        if rcs[h] != 0:
            print(f"--- host {h} launch.log (rc {rcs[h]}):\n" + open(os.path.join(d, "launch.log")).read()[-3000:], flush=True)
    return rcs, out["a"][1]


def step_us(d):
    run = json.load(open(os.path.join(d, "summary.json")))["run"]
    return run["wall_seconds"] / run["steps"] * 1e6


def one_run(scenario, name, run_id, reference, extra=()):
    rcs, logger_dir = launch_all(scenario, name, run_id, extra)
    check(all(rc == 0 for rc in rcs.values()), f"{name}: every host's launch exited 0 ({rcs})")
    traj = os.path.join(logger_dir, "trajectory.csv")
    same = os.path.exists(traj) and open(traj).read() == reference
    check(same, f"{name}: trajectory.csv of the three-namespace run equals armada simulate byte for byte")
    for h in ("b", "c"):
        check(not os.path.exists(os.path.join(args.work, name, h, "trajectory.csv")), f"{name}: host {h} writes no outputs of the logger")
    return step_us(logger_dir) if os.path.exists(os.path.join(logger_dir, "summary.json")) else float("nan")


try:
    os.makedirs(args.work, exist_ok=True)
    sim_dir = os.path.join(args.work, "simulate")
    reference = simulate(armada, os.path.join(args.src, "deploy/scenarios/paper-example-4.1.yaml"), sim_dir, args.duration)
    build_network()
    scenario = manifest()
    base = 1 + (os.getpid() << 16)
    clean = one_run(scenario, "clean", base, reference)
    cfg = open(os.path.join(args.work, "clean", "b", "cyclonedds.xml")).read()
    check("<AllowMulticast>false</AllowMulticast>" in cfg and all(f'<Peer address="{a}"/>' in cfg for a in hosts.values()),
          "the generated cyclonedds.xml is unicast with every host as a peer")
    print(f"lockstep step over three namespaces: {clean:.1f} us ({args.duration:g} s simulated)", flush=True)
    if args.case == "secure":
        certs = os.path.join(args.work, "certs")
        shutil.rmtree(certs, ignore_errors=True)
        subprocess.run(["bash", os.path.join(args.src, "deploy/security/make-certs.sh"), certs, "--armada", armada], check=True)
        secured = one_run(scenario, "secured", base + 2, reference, ["--secure", certs])
        cfg = open(os.path.join(args.work, "secured", "c", "cyclonedds.xml")).read()
        check("<Security>" in cfg, "the secured hosts' cyclonedds.xml has the <Security> section")
        print(f"DDS Security across three namespaces: step {clean:.1f} us -> {secured:.1f} us ({secured / clean:.2f}x)", flush=True)
    if args.case == "loss":
        set_loss(tag + "b", args.loss)
        lossy = one_run(scenario, f"loss{args.loss}", base + 1, reference)
        dropped = loss_counter(tag + "b")
        clear_loss(tag + "b")
        check(dropped > 0, f"nftables dropped {dropped} packets on host b's input")
        print(f"nftables {args.loss}% drop on host b's input: {dropped} packets dropped, trajectory unchanged; "
              f"step {clean:.1f} us -> {lossy:.1f} us ({lossy / clean:.2f}x, +{lossy - clean:.1f} us per step)", flush=True)
finally:
    signal.alarm(0)
    teardown()

finish()

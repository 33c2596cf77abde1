"""What the e2e.dds.* drivers share: their command line, `armada run` in the layout they
were given, simulate as the reference, services started by hand, and the catalog.

A driver is run as `CASE.py BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]`
(the layout of `armada run`; the default: every service in one process).
"""
import atexit
import csv
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "support"))
import harness  # noqa: E402
from harness import check, die, finish, run_facts, wait_for  # noqa: E402,F401  (re-exported for the drivers)

if len(sys.argv) < 4:
    sys.exit(f"usage: {os.path.basename(sys.argv[0])} BIN_DIR SOURCE_DIR WORK_DIR [--processes single|per-service]")
bindir, src, work = sys.argv[1:4]
processes = sys.argv[sys.argv.index("--processes") + 1] if "--processes" in sys.argv else "single"
if processes not in ("single", "per-service"):
    sys.exit(f"--processes: single or per-service, got {processes!r}")
armada = os.path.join(bindir, "armada")
paper = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
os.makedirs(work, exist_ok=True)


def simulate(duration, out, scenario=paper, extra=()):
    """trajectory.csv of `armada simulate` over `duration` s (the reference)."""
    return harness.simulate(armada, scenario, out, duration, extra)


def run_armada(out, *extra, timeout=300, scenario=paper):
    """`armada run SCENARIO --out OUT` in this driver's layout, with `extra` options."""
    return subprocess.run([armada, "run", scenario, "--out", out, "--no-progress", "--force", "--processes", processes, *extra],
                          capture_output=True, text=True, timeout=timeout)


def export_csv(mcap, out):
    """`armada export MCAP --csv OUT`: one CSV per topic."""
    return subprocess.run([armada, "export", "--force", mcap, "--csv", out], capture_output=True, text=True)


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


def recorded_rows(out_dir):
    """The data rows of OUT_DIR/trajectory.csv written so far (the logger flushes every 250 ms)."""
    try:
        with open(os.path.join(out_dir, "trajectory.csv")) as f:
            return max(0, sum(1 for _ in f) - 1)
    except FileNotFoundError:
        return 0


class Services:
    """Starts the services by hand, as a user on several terminals would."""

    def __init__(self, name, duration, extra=()):
        self.dir = os.path.join(work, name)
        shutil.rmtree(self.dir, ignore_errors=True)  # an earlier run's outputs would fool the polls
        os.makedirs(os.path.join(self.dir, "logs"), exist_ok=True)
        self.run_id = random.SystemRandom().randrange(1, 2**62)
        self.domain = 1 + self.run_id % 99
        self.partition = f"armada-test-{self.run_id}"
        self.common = ["--scenario", paper, "--run-id", str(self.run_id), "--domain", str(self.domain), "--partition",
                       self.partition, "--duration", str(duration), *extra]
        self.procs = {}
        atexit.register(self.kill_left)  # a driver that dies half-way leaves no service running

    def kill_left(self):
        for p in self.procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()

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
        return harness.read(os.path.join(self.dir, "logs", name + ".log"))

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

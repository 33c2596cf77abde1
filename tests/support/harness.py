"""The e2e harness: what the Python drivers of the real binaries share (tests/e2e,
tests/js, tests/multihost, tests/security). Python standard library only.

A driver puts this folder on its path and imports what it uses:

    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
    from harness import check, die, finish, run, simulate

check() prints "ok   WHAT" or "FAIL WHAT" and counts the failure (the driver goes on);
die() is a failure after which nothing else can be checked (exit 1 at once); finish()
ends the driver: exit 0 when every check passed, else 1. skip() exits 77 (ctest's
SKIP_RETURN_CODE) for a missing prerequisite. Expectations about a run come from its
summary.json (run_facts), not from numbers copied out of a preset.
"""
import json
import os
import re
import shutil
import subprocess
import sys

SKIP = 77  # ctest SKIP_RETURN_CODE of the tests that need root, openssl or network namespaces
INSTALL_HINT = "run deploy/install-test-deps.sh (as root or with sudo), then re-run the tests"
failures = []


def check(cond, what):
    """Prints the check and its outcome; counts a failure. Returns cond as a bool."""
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)
    return bool(cond)


def die(what):
    """A failure that leaves nothing else to check: exit 1 now."""
    print("FAIL " + what, flush=True)
    sys.exit(1)


def skip(why):
    """A prerequisite is missing: ctest reports the test as skipped (exit 77). Where the
    prerequisites must be there (CI runs as root on a machine that has them: .ci/run sets
    ARMADA_TESTS_MUST_RUN=1), a skip is a failure instead, so that coverage cannot vanish
    unseen."""
    if os.environ.get("ARMADA_TESTS_MUST_RUN") == "1":
        die("would skip, but ARMADA_TESTS_MUST_RUN=1 says it must run here: " + why)
    print("SKIP: " + why, flush=True)
    sys.exit(SKIP)


def finish(label=None):
    """Prints the verdict and exits: 0 when every check passed, else 1."""
    verdict = f"{len(failures)} check(s) failed" if failures else "all checks passed"
    print((f"{label}: " if label else "") + verdict, flush=True)
    sys.exit(1 if failures else 0)


def run(exe, *args, timeout=600, **kw):
    """Runs EXE ARGS... to completion, capturing text stdout and stderr."""
    return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, timeout=timeout, **kw)


def read(path):
    with open(path) as fh:
        return fh.read()


def write(path, text):
    with open(path, "w") as fh:
        fh.write(text)
    return path


def load_json(path):
    with open(path) as fh:
        return json.load(fh)


def tail(text, n=1500):
    """The last n characters of text (of a command's output, for a failure message)."""
    text = text or ""
    return text if len(text) <= n else "..." + text[-n:]


def quoted(text):
    """Another program's output, indented so that its FAIL lines are not read as this test's."""
    return "\n".join("    | " + line for line in (text or "").rstrip().splitlines())


def require(tool, what=None):
    """The path of `tool` on PATH; a clear failure (not a skip) when it is missing."""
    path = shutil.which(tool)
    if path is None:
        die(f"`{tool}` is not on PATH{' (' + what + ')' if what else ''}: {INSTALL_HINT}")
    return path


def node_major(minimum=18):
    """The major version of `node` on PATH; fails when it is missing or older than `minimum`."""
    require("node")
    v = subprocess.run(["node", "--version"], capture_output=True, text=True).stdout.strip()
    m = re.match(r"v(\d+)\.", v)
    if not m or int(m.group(1)) < minimum:
        die(f"node {v} is too old (>= {minimum} needed): {INSTALL_HINT}")
    return int(m.group(1))


def simulate(armada, scenario, out, duration=None, extra=()):
    """`armada simulate SCENARIO --out OUT [--duration S] [EXTRA...]`; dies if it fails.
    Returns trajectory.csv's text (the reference every DDS run is compared with)."""
    extra = ([] if duration is None else ["--duration", duration]) + list(extra)
    r = run(armada, "simulate", "--force", scenario, *extra, "--out", out)
    if r.returncode != 0:
        die(f"armada simulate {scenario} exits {r.returncode}: {r.stderr.strip()[-500:]}")
    return read(os.path.join(out, "trajectory.csv"))


def ticks(seconds, period):
    """Whole periods in `seconds` (both in seconds, period a divisor)."""
    n = round(seconds / period)
    assert abs(n * period - seconds) < 1e-9 * max(1.0, seconds), f"{seconds} s is not a multiple of {period} s"
    return n


class run_facts:
    """What a run's summary.json says about its scenario, and the counts that follow:
    steps K = duration / step (an in-process run computes steps 1..K; a DDS run records
    steps 0..K, K + 1 of them); trajectory.csv has a row per follower at t = 0 and every
    sample period up to the duration."""

    def __init__(self, summary):
        sc = summary["scenario"]
        self.step, self.duration, self.sample_period = sc["step"], sc["duration"], sc["sample_period"]
        self.followers = len(summary["followers"])
        self.steps = ticks(self.duration, self.step)
        self.samples = ticks(self.duration, self.sample_period) + 1
        self.rows = self.followers * self.samples

    @classmethod
    def of(cls, out_dir):
        return cls(load_json(os.path.join(out_dir, "summary.json")))


def scenario_followers(armada, scenario):
    """How many followers `scenario` has, as `armada validate` reads it."""
    r = run(armada, "validate", scenario)
    m = re.search(r"^  followers: (\d+)$", r.stdout, re.M)
    if r.returncode != 0 or m is None:
        die(f"armada validate {scenario} exits {r.returncode}: {r.stderr.strip()[-300:]}")
    return int(m.group(1))


def wait_for(condition, timeout, what, period=0.05):
    """Polls `condition()` until it is true or `timeout` s passed (no sleep that assumes a
    run's speed: the test waits for what the run records). Returns whether it came."""
    import time
    deadline = time.time() + timeout
    while time.time() < deadline:
        if condition():
            return True
        time.sleep(period)
    print(f"waited {timeout} s for {what}: it did not come", flush=True)
    return False

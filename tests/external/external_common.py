"""What the external.* drivers share: `armada run --external NAME` started in the
background, the `external:` line it prints, the external program started from the setup
file armada wrote (OUT/external/NAME.json), and the reference (`armada simulate`)."""
import json
import os
import re
import subprocess
import sys
import threading

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402
from harness import check, die, finish, load_json, read, wait_for  # noqa: E402,F401  (re-exported)

EXTERNAL_LINE = re.compile(r"^external: (services=\S+(?: \w+=\S+)*)$")


class external_run:
    """`armada run SCENARIO --out OUT --external NAME ...` in the background: its stdout and
    stderr are collected as they come; `wait_external_line()` returns the fields of the
    `external:` line (what a user's program is given)."""

    def __init__(self, armada, scenario, out, names, *extra):
        self.out = out
        self.cmd = [armada, "run", scenario, "--out", out, "--no-progress", "--force", "--external", ",".join(names), *extra]
        self.p = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.stdout, self.stderr = [], []
        self.line = threading.Event()
        self.fields = None
        threading.Thread(target=self._pump, args=(self.p.stdout, self.stdout, True), daemon=True).start()
        threading.Thread(target=self._pump, args=(self.p.stderr, self.stderr, False), daemon=True).start()

    def _pump(self, stream, into, watch):
        for line in stream:
            into.append(line)
            m = EXTERNAL_LINE.match(line.rstrip("\n")) if watch else None
            if m:  # KEY=VALUE pairs (the protocol may add some)
                f = dict(kv.split("=", 1) for kv in m.group(1).split(" "))
                self.fields = {**f, "services": f["services"].split(","), "run_id": int(f["run_id"]), "domain": int(f["domain"]),
                               "protocol": int(f["protocol"])}
                self.line.set()
        if watch:
            self.line.set()  # (it ended without the line)

    def wait_external_line(self, timeout=120):
        self.line.wait(timeout)
        if not self.fields:
            die(f"{' '.join(self.cmd)}: no 'external:' line (exit {self.p.poll()}):\n{self.text()}")
        return self.fields

    def setup(self, name):
        return os.path.join(self.out, "external", name + ".json")

    def wait(self, timeout=600):
        try:
            return self.p.wait(timeout)
        except subprocess.TimeoutExpired:
            self.p.kill()
            die(f"armada run did not end within {timeout} s:\n{self.text()}")

    def text(self):
        return harness.tail("".join(self.stdout) + "".join(self.stderr), 3000)


def start_external(exe, setup, log, *extra):
    """The external program with its setup file, output to `log`."""
    f = open(log, "w")
    return subprocess.Popen([exe, "--setup", setup, *extra], stdout=f, stderr=subprocess.STDOUT)


def wait_exit(p, timeout, what):
    try:
        return p.wait(timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()
        die(f"{what} did not exit within {timeout} s")


def services_of(summary):
    return {s["service"]: s for s in summary.get("services", [])}


def edited_setup(setup, out, **changes):
    """A copy of a setup file with top-level fields changed (a wrong run id, ...)."""
    doc = json.load(open(setup))
    doc.update(changes)
    with open(out, "w") as f:
        json.dump(doc, f, indent=2)
    return out

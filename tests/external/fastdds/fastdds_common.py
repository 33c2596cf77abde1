"""What the external.fastdds.* drivers share: the Fast DDS programs (or the reason they are
missing: a skip), `armada run` in the background with the line a script reads, the catalog.

A driver is run as `CASE.py BIN_DIR SOURCE_DIR WORK_DIR --fastdds DIR|missing:WHY` (DIR holds
armada_fastdds_reader and armada_fastdds_leader; tests/external/fastdds/CMakeLists.txt).
The e2e.dds helpers (tests/e2e/dds/dds_common.py) and the harness come with it.
"""
import json
import os
import re
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "e2e", "dds"))
from dds_common import armada, paper, work, check, die, finish, simulate, export_csv  # noqa: E402,F401
import harness  # noqa: E402

XCDR1 = "dds.representation=xcdr1"
if "--fastdds" not in sys.argv:
    sys.exit(f"usage: {os.path.basename(sys.argv[0])} BIN_DIR SOURCE_DIR WORK_DIR --fastdds DIR|missing:WHY")
fastdds_dir = sys.argv[sys.argv.index("--fastdds") + 1]
if fastdds_dir.startswith("missing:"):
    harness.skip(f"Fast DDS is not installed ({fastdds_dir[len('missing:'):]}): apt-get install libfastrtps-dev fastddsgen "
                 f"(or {harness.INSTALL_HINT}), then configure the build again")
reader_bin = os.path.join(fastdds_dir, "armada_fastdds_reader")
leader_bin = os.path.join(fastdds_dir, "armada_fastdds_leader")
for b in (reader_bin, leader_bin):
    if not os.access(b, os.X_OK):
        die(f"{b} is missing: build the targets armada_fastdds_reader and armada_fastdds_leader")


class background:
    """A program run in the background, its output (stdout and stderr) in WORK/NAME.log."""

    def __init__(self, name, *cmd):
        self.log = os.path.join(work, name + ".log")
        print("$ " + " ".join(map(str, cmd)), flush=True)
        self.fh = open(self.log, "w")
        self.proc = subprocess.Popen(list(map(str, cmd)), stdout=self.fh, stderr=subprocess.STDOUT, text=True)

    def text(self):
        return harness.read(self.log)

    def line(self, pattern, timeout=60):
        """The first match of `pattern` (a regex) in its output; dies when it never comes."""
        until = time.time() + timeout
        while time.time() < until:
            m = re.search(pattern, self.text(), re.M)
            if m:
                return m
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        self.kill()
        die(f"no line /{pattern}/ in {self.log}:\n" + harness.quoted(harness.tail(self.text(), 3000)))

    def wait(self, timeout):
        try:
            rc = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            rc = None
        self.fh.close()
        return rc

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def catalog_readers(topic, scenario=paper):
    """The services that read `topic` in a run of `scenario` (armada catalog)."""
    c = subprocess.run([armada, "catalog", scenario, "--json"], capture_output=True, text=True, check=True)
    for t in json.loads(c.stdout)["topics"]:
        if t["name"] == topic:
            return t["readers"]
    die(f"armada catalog {scenario}: no topic {topic}")


def number(text):
    """A CSV field as Python reads it exactly: int for an integer (run ids need 64 bits), else float."""
    return int(text) if re.fullmatch(r"-?[0-9]+", text) else float(text)


def read_csv(path):
    """(header, rows) of a CSV of numbers (`armada export --csv`, armada_fastdds_reader)."""
    lines = harness.read(path).splitlines()
    return lines[0].split(","), [[number(x) for x in line.split(",")] for line in lines[1:] if line]


def read_export(path):
    """read_csv of an `armada export --csv` file without its first two columns (log_time_ns,
    publish_time_ns: the recording's), so that a row starts with the sample's run_id."""
    header, rows = read_csv(path)
    if header[:2] != ["log_time_ns", "publish_time_ns"]:
        die(f"{path}: the columns do not start with log_time_ns,publish_time_ns: {header[:4]}")
    return header[2:], [row[2:] for row in rows]

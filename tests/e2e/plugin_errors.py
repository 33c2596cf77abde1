#!/usr/bin/env python3
"""e2e.laws.plugin_errors: a law plugin that is wrong, or fails during the run, is never a silent
wrong run (issue #22). With the real binaries: validate refuses a missing library, one of another
ABI and one without the entry symbol, naming the override, the follower and the library (exit 2);
simulate with a plugin that reports an error at step 100 exits 1 with its message and keeps the
trajectory rows it had written; armada run with a plugin that gives a NaN torque fails (exit 1) in
both process layouts, naming the follower, the library and the torque.

usage: plugin_errors.py BIN_DIR SOURCE_DIR WORK_DIR
"""
import os
import shutil
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import harness  # noqa: E402
from harness import check, finish  # noqa: E402

bindir, src, work = sys.argv[1:4]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
armada = os.path.join(bindir, "armada")
lib = os.path.join(os.path.dirname(os.path.abspath(bindir)), "lib")
sc = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")


def plugin(path):
    return "followers[1].controller={law: plugin, library: %s}" % path


for name, expect in [("/nonexistent/libnothing.so", "cannot be loaded"),
                     (os.path.join(lib, "libbad_law_abi.so"), "is built for law plugin ABI version 99, this armada has version 1"),
                     (os.path.join(lib, "libbad_law_no_entry.so"), "does not export armada_law_entry")]:
    r = harness.run(armada, "validate", sc, "--set", plugin(name))
    err = r.stderr.strip()
    check(r.returncode == 2, f"validate refuses {os.path.basename(name)} with exit 2 (got {r.returncode})")
    check(err.startswith("armada: error: --set " + plugin(name)) and "follower 2: law plugin " + name in err and expect in err,
          f"... naming the override, follower 2, the library and why: {err[-300:]}")

bad = os.path.join(lib, "libbad_law_compute_fails.so")
out = os.path.join(work, "sim")
r = harness.run(armada, "simulate", sc, "--out", out, "--set", plugin(bad))
check(r.returncode == 1, f"simulate with a plugin that fails at step 100 exits 1 (got {r.returncode})")
check("follower 2: law plugin " + bad + ": compute failed: the sensor is on fire" in r.stderr, "... with the plugin's message: " + r.stderr[-300:])
rows = open(os.path.join(out, "trajectory.csv")).read().splitlines()[1:]
check(len(rows) == 40, f"... and the rows of steps 0..90 it wrote are kept (4 followers x 10 samples; {len(rows)} found)")

nan = os.path.join(lib, "libbad_law_nan.so")
for layout in ("single", "per-service"):
    r = harness.run(armada, "run", sc, "--out", os.path.join(work, "dds-" + layout), "--no-progress", "--processes", layout,
                    "--set", plugin(nan), timeout=300)
    text = r.stdout + r.stderr
    check(r.returncode == 1, f"{layout}: armada run with a NaN torque from a plugin exits 1 (got {r.returncode})")
    check("follower 2: law plugin " + nan + ": compute gave a torque that is not finite (tau[2] = nan)" in text,
          f"{layout}: ... naming the follower, the library and the torque: {text[-400:]}")
finish()

#!/usr/bin/env python3
"""A full disk during `armada run`: the run says which file and the OS's error on the
terminal, exits 1 (FAILED), leaves no empty report.html, and what the logger wrote up to the
failure stays readable (`armada export` reads the truncated run.mcap). The output folder is a
1 MB tmpfs that this test mounts (root; exit 77, skipped, otherwise), in both layouts.

usage: full_disk.py BIN_DIR SOURCE_DIR WORK_DIR
"""
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from harness import check, finish, skip  # noqa: E402

bindir, src, work = sys.argv[1:4]
armada = os.path.join(bindir, "armada")
scenario = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")

if os.geteuid() != 0:
    skip("mounting a small tmpfs needs root")

for layout in ("single", "per-service"):
    disk = os.path.join(os.path.abspath(work), f"disk-{layout}")
    os.makedirs(disk, exist_ok=True)
    m = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", disk], capture_output=True, text=True)
    if m.returncode != 0:  # root without CAP_SYS_ADMIN (some containers)
        skip(f"cannot mount a tmpfs: {m.stderr.strip()}")
    try:
        out = os.path.join(disk, "o")
        r = subprocess.run([armada, "run", scenario, "--duration", "20", "--out", out, "--no-progress", "--processes", layout],
                           capture_output=True, text=True, timeout=300)
        print("\n".join("    | " + line for line in (r.stdout + r.stderr).splitlines()[-8:]), flush=True)
        check(r.returncode == 1, f"{layout}: exit 1 (FAILED) on a full disk ({r.returncode})")
        check("No space left on device" in r.stderr and ("run.mcap" in r.stderr or "trajectory.csv" in r.stderr),
              f"{layout}: the terminal names the file and the OS error")
        check("FAILED" in r.stdout, f"{layout}: the last line says FAILED")
        check(not os.path.exists(os.path.join(out, "report.html")), f"{layout}: no empty report.html is left")
        e = subprocess.run([armada, "export", "--force", os.path.join(out, "run.mcap"), "--csv", os.path.join(work, f"csv-{layout}")],
                           capture_output=True, text=True, timeout=120)
        m = re.search(r"exported (\d+) messages", e.stdout)
        check(e.returncode == 0 and m and int(m.group(1)) > 0, f"{layout}: the truncated run.mcap reads ({e.stdout.strip()[-120:]})")
        check(os.path.getsize(os.path.join(out, "trajectory.csv")) > 0, f"{layout}: trajectory.csv keeps the rows written")
    finally:
        subprocess.run(["umount", "-l", disk])

finish("full_disk")

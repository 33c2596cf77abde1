#!/usr/bin/env python3
"""browser.sweep: armada sweep over a 4 x 4 delay x loss grid of Example 4.1: sweep.csv has every cell,
losses show in the drop counts, and sweep.html renders in headless Chromium.

usage: sweep.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
"""
import csv
import os
import re
import shutil
import subprocess

from record_common import (bindir, src, work, check, finish, tail, check_report, require_js_deps,
    require_chromium, require_armada, scenario_followers)

# armada sweep over a 4 x 4 delay x loss grid of Example 4.1: the table has every cell,
# losses show in the drop counts, and the heatmap page renders in headless Chromium.
require_js_deps()
require_chromium()
require_armada()
out_dir = os.path.join(work, "sweep")
shutil.rmtree(out_dir, ignore_errors=True)
scenario = os.path.join(src, "deploy/scenarios/paper-example-4.1.yaml")
delays, losses = ["0", "0.01", "0.05", "0.1"], ["0", "0.1", "0.3", "0.5"]
n_cells, n_followers = len(delays) * len(losses), scenario_followers(os.path.join(bindir, "armada"), scenario)
r = subprocess.run([os.path.join(bindir, "armada"), "sweep", "--force", scenario, "--delay", ",".join(delays), "--loss", ",".join(losses),
                    "--out", out_dir, "--jobs", "2", "--duration", "5"], capture_output=True, text=True, timeout=600)
check(r.returncode == 0, "armada sweep exits 0: " + tail(r.stderr))
rows = list(csv.DictReader(open(os.path.join(out_dir, "sweep.csv"))))
check(len(rows) == n_cells * n_followers, f"sweep.csv has {n_cells} cells x {n_followers} followers ({len(rows)} rows)")
cells = {(row["delay_s"], row["loss"]): row for row in rows}
check(len(cells) == n_cells, f"{n_cells} distinct (delay, loss) cells")
by_cell = {}
for row in rows:
    by_cell.setdefault((row["delay_s"], row["loss"]), []).append(row)
for (d, l), rs in sorted(by_cell.items()):
    check(sorted(int(r["follower"]) for r in rs) == list(range(1, n_followers + 1)), f"cell delay {d} loss {l}: a row per follower")
    # The counts are the cell's (the same on each of its rows); a run that sends nothing is no sweep.
    sent, dropped = int(rs[0]["neighbour_samples_sent"]), int(rs[0]["neighbour_samples_dropped"])
    check(all((int(r["neighbour_samples_sent"]), int(r["neighbour_samples_dropped"])) == (sent, dropped) for r in rs),
          f"cell delay {d} loss {l}: one count per cell")
    p = float(l)
    sigma = (sent * p * (1 - p)) ** 0.5
    check(sent > 1000 and abs(dropped - p * sent) <= 5 * sigma + 1, f"cell delay {d} loss {l}: dropped {dropped} of {sent}")
rc, _ = check_report(os.path.join(out_dir, "sweep.html"), "--min-svg", "0")
check(rc == 0, "sweep.html renders in headless Chromium without console errors")
# What the page says: a table per follower and one of divergence, each cell's RMS as in sweep.csv.
html = open(os.path.join(out_dir, "sweep.html")).read()
check(html.count("<table>") == n_followers + 1, f"sweep.html has {n_followers} follower tables and the divergence table")
tables = html.split("<table>")[1:]
for i in range(n_followers):
    t = tables[i]
    check(f"<caption>follower {i + 1}</caption>" in t, f"table {i + 1} is follower {i + 1}'s")
    shown = re.findall(r"<td style=\"background:[^\"]*\">([^<]*)</td>", t)
    want = []
    for dd in delays:
        for ll in losses:
            r = next(r for r in by_cell[(dd, ll)] if int(r["follower"]) == i + 1)
            want.append("✕" if r["rms_e_last10"] == "" else f"{float(r['rms_e_last10']):.4g}")
    check(shown == want, f"follower {i + 1}: the page shows each cell's RMS of sweep.csv ({shown[:4]}... vs {want[:4]}...)")

finish("sweep")

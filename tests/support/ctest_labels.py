#!/usr/bin/env python3
"""Every ctest test has a label: lists the labels of a build tree with their test counts and
the time ctest last recorded for them (Testing/Temporary/CTestCostData.txt, the average per
test, summed), and fails naming any test without a label. docs/testing.md's label table
comes from this.

usage: ctest_labels.py [BUILD_DIR]   (default: build)
"""
import json
import os
import subprocess
import sys

build = sys.argv[1] if len(sys.argv) > 1 else "build"
r = subprocess.run(["ctest", "--test-dir", build, "--show-only=json-v1"], capture_output=True, text=True)
if r.returncode != 0:
    sys.exit(f"ctest --test-dir {build} --show-only=json-v1 failed: {r.stderr.strip()}")
tests = json.loads(r.stdout)["tests"]
cost = {}
cost_file = os.path.join(build, "Testing", "Temporary", "CTestCostData.txt")
if os.path.exists(cost_file):
    for line in open(cost_file):
        parts = line.rstrip("\n").rsplit(" ", 2)  # NAME RUNS AVERAGE_SECONDS (names may hold spaces)
        if line.startswith("---"):
            break  # the failed tests follow
        if len(parts) == 3 and parts[1].isdigit():
            cost[parts[0]] = float(parts[2])

labels, unlabeled = {}, []
for t in tests:
    props = {p["name"]: p["value"] for p in t.get("properties", [])}
    names = props.get("LABELS", [])
    if not names:
        unlabeled.append(t["name"])
    for label in names:
        labels.setdefault(label, []).append(t["name"])

print(f"{len(tests)} tests")
for label, names in sorted(labels.items()):
    timed = [cost[n] for n in names if n in cost]
    print(f"  {label:<10} {len(names):4} tests, {sum(timed):7.1f} s recorded for {len(timed)} of them")
if unlabeled:
    print(f"{len(unlabeled)} tests without a label:")
    for n in unlabeled:
        print("  " + n)
    sys.exit(1)
print("every test has a label")

#!/usr/bin/env python3
"""external.refusals: an external service that is not what the run expects is refused with
a message naming it, and the run fails (exit 1) instead of waiting for ever:
- one that never comes (nothing started): named after --external-timeout;
- one of another run (its setup's run id changed): the run id in its readers' tags is
  refused by the writers that would have waited for it;
- one that claims another sender id in its headers: refused as unknown_sender, naming the
  writer the catalog expects;
- one of another protocol version (its readers' USER_DATA tag): refused by the writers
  that would have waited for it.

usage: refusals.py BIN_DIR SOURCE_DIR WORK_DIR --exe EXTERNAL_PLANT
"""
import argparse
import os

from external_common import check, edited_setup, external_run, finish, start_external, wait_exit

ap = argparse.ArgumentParser()
ap.add_argument("bindir")
ap.add_argument("src")
ap.add_argument("work")
ap.add_argument("--exe", required=True)
a = ap.parse_args()
armada = os.path.join(a.bindir, "armada")
paper = os.path.join(a.src, "deploy/scenarios/paper-example-4.1.yaml")
os.makedirs(a.work, exist_ok=True)


def refused(case, expect, *ext_args, setup_change=None, start=True, timeout="60"):
    out = os.path.join(a.work, case)
    run = external_run(armada, paper, out, ["plant-2"], "--duration", "1", "--external-timeout", timeout)
    run.wait_external_line()
    ext = None
    if start:
        setup = run.setup("plant-2")
        if setup_change:
            setup = edited_setup(setup, os.path.join(a.work, case + ".json"), **setup_change(run.fields))
        ext = start_external(a.exe, setup, os.path.join(a.work, case + ".log"), *ext_args)
    rc = run.wait(300)
    if ext is not None:
        if ext.poll() is None:
            ext.terminate()
        wait_exit(ext, 60, "the external plant")
    text = run.text()
    check(rc == 1, f"{case}: armada run fails (exit 1), got {rc}:\n{text}")
    for e in expect:
        check(e in text, f"{case}: armada run says {e!r}:\n{text}")


refused("missing", ["external service plant-2 never came", "--external-timeout"], start=False, timeout="3")
refused("run_id", ["external service plant-2 was refused", "plant-2's reader of TorqueCommand_2 is of run", "this run is"],
        setup_change=lambda f: {"run_id": f["run_id"] + 1, "partition": f["partition"]})
refused("sender_id", ["external service plant-2 was refused", "unknown_sender", "JointState_2 is written by plant-2 (sender 2)"],
        "--sender-id", "5")
refused("protocol", ["external service plant-2 was refused", "plant-2 speaks armada protocol 2, this run speaks 1"],
        "--protocol-version", "2")
finish()

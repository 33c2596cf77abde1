#!/usr/bin/env python3
"""e2e.live.layout: deploy/foxglove/armada-layout.json: every panel of the tree is configured, and every
message path names a topic that `armada run --live` of Example 4.1 (4 followers) really
advertises and a member that the topic's type has (IDL) or the armada/live JSON schema defines.

usage: layout.py BIN_DIR SOURCE_DIR WORK_DIR JS_DIR
"""
import json
import os
import re

from live_common import armada_live_run, check, finish, idl, quoted, src, stuck_client, work
layout = json.load(open(os.path.join(src, "deploy/foxglove/armada-layout.json")))
cfg = layout["configById"]

def panels(node):
    if isinstance(node, str):
        return [node]
    return panels(node["first"]) + panels(node["second"])

used = panels(layout["layout"])
for tab in (c for k, c in cfg.items() if k.startswith("Tab!")):
    used += [t["layout"] for t in tab["tabs"]]
check(set(used) == set(cfg), f"panels in the tree = configured panels ({sorted(set(used) ^ set(cfg))} differ)")
# What the product advertises: a client on a real run reads the advertise messages until
# the last robot's torque topic is there (the server advertises every topic at its start).
proc, ws, page, lines, pump = armada_live_run(os.path.join(work, "out"), mode="lockstep", duration=2, rate=50)
client = stuck_client(ws)
client.subscribe_all("TorqueCommand_4", timeout=60)
topics = set(client.channels.values())
client.sock.close()
rc = proc.wait(timeout=120)
pump.join(10)
check(rc == 0, f"armada run --live exits 0 ({rc})" + ("" if rc == 0 else quoted("".join(lines)[-1500:])))
check({"LeaderState", "armada/live", "TorqueCommand_4"} <= topics, f"the run advertised its topics: {sorted(topics)}")
idl_text = open(idl).read()
members = {}
for m in re.finditer(r"struct\s+(\w+)\s*\{(.*?)\};", idl_text, re.S):
    members[m.group(1)] = set(re.findall(r"(\w+)\s*;", re.sub(r"//.*", "", m.group(2))))
paths = [p["value"] for c in cfg.values() for p in c.get("paths", [])]
paths += [c["topicToRender"] for c in cfg.values() if "topicToRender" in c]
check(len(paths) >= 10, f"{len(paths)} message paths in the layout")
for p in paths:
    m = re.match(r'^(?:"([^"]+)"|([A-Za-z0-9_/]+))(?:\.(\w+))?', p)
    topic, member = (m.group(1) or m.group(2)), m.group(3)
    check(topic in topics, f"{p}: topic {topic} is advertised")
    if member and topic == "armada/live":
        check(member == "followers", f"{p}: armada/live has member {member}")
    elif member:
        type_name = re.sub(r"_\d+$", "", topic)
        check(member in members.get(type_name, set()), f"{p}: {type_name} has member {member}")

finish("layout")

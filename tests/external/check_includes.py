#!/usr/bin/env python3
"""external.includes: the external services in tests/external/ are written from
docs/protocol.md with Cyclone DDS's C API, idlc's output of idl/armada.idl ("armada.h"),
nlohmann json, Eigen and the standard library; of armada's own code only libs/core (the
math of their model). Fails naming every other include (anything of libs/ outside
libs/core, include/armada/, an armada header that is not libs/core's).

usage: check_includes.py SOURCE_DIR
"""
import os
import re
import sys

src = sys.argv[1]
here = os.path.join(src, "tests", "external")
core = os.path.join(src, "libs", "core", "include")
include = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]', re.M)
allowed_prefixes = ("dds/dds.h", "nlohmann/json.hpp", "Eigen/", "eigen3/")
bad, seen = [], 0
for sub in ("plant", "follower"):
    d = os.path.join(here, sub)
    if not os.path.isdir(d):
        bad.append(f"{d}: missing (the external {sub})")
        continue
    for root, _, files in os.walk(d):
        for f in files:
            if not f.endswith((".c", ".cc", ".cpp", ".h", ".hpp")):
                continue
            path = os.path.join(root, f)
            text = open(path, encoding="utf-8").read()
            for kind, name in include.findall(text):
                seen += 1
                rel = os.path.relpath(path, src)
                if name == "armada.h" or name.startswith(allowed_prefixes):
                    continue
                if name.startswith("armada/"):
                    if os.path.isfile(os.path.join(core, name)):
                        continue
                    bad.append(f"{rel}: #include {kind}{name}: an armada header outside libs/core")
                    continue
                if kind == '"':
                    local = os.path.normpath(os.path.join(root, name))
                    if local.startswith(d + os.sep) and os.path.isfile(local):
                        continue  # its own header
                    bad.append(f"{rel}: #include \"{name}\": not its own header, not libs/core's")
                    continue
                if "/" in name and not name.startswith(("sys/", "bits/", "netinet/", "arpa/")):
                    bad.append(f"{rel}: #include <{name}>: not the standard library, Cyclone's C API, Eigen or nlohmann json")
if bad:
    print("\n".join(bad))
    sys.exit(1)
print(f"{seen} includes checked: only the C/C++ library, <dds/dds.h>, armada.h (idlc), Eigen, nlohmann json and libs/core")

#!/usr/bin/env python3
"""external.includes: the external services in tests/external/ are written from
docs/protocol.md with Cyclone DDS's C API, idlc's output of idl/armada.idl ("armada.h"),
nlohmann json, Eigen and the standard library; of armada's own code only libs/core (the
math of their model). Fails naming every other include (anything of libs/ outside
libs/core, include/armada/, an armada header that is not libs/core's).

usage: check_includes.py SOURCE_DIR [--self-test]   (--self-test: it must refuse a planted
include of libs/services, of include/armada/ and of a local header outside its folder)
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

src = sys.argv[1]
if "--self-test" in sys.argv:
    tmp = tempfile.mkdtemp()
    try:
        shutil.copytree(os.path.join(src, "libs", "core", "include"), os.path.join(tmp, "libs", "core", "include"))
        for sub, line in (("plant", '#include "armada/services/wire.hpp"'), ("follower", "#include <armada/law_plugin.h>")):
            os.makedirs(os.path.join(tmp, "tests", "external", sub))
            with open(os.path.join(tmp, "tests", "external", sub, "x.cpp"), "w") as f:
                f.write('#include <vector>\n#include "armada/nodes.hpp"\n' + line + '\n#include "../../../libs/dds/x.hpp"\n')
        r = subprocess.run([sys.executable, sys.argv[0], tmp], capture_output=True, text=True)
        want = ["armada/services/wire.hpp", "armada/law_plugin.h", "../../../libs/dds/x.hpp"]
        missing = [w for w in want if w not in r.stdout]
        if r.returncode == 0 or missing or "armada/nodes.hpp" in r.stdout:
            sys.exit(f"self-test: the check did not refuse exactly the planted includes (exit {r.returncode}):\n{r.stdout}")
        print("self-test: the planted includes were refused, libs/core's accepted")
    finally:
        shutil.rmtree(tmp)
    sys.exit(0)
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

#!/usr/bin/env python3
"""The module layering, enforced: every project include ("MODULE/...") in a module's sources must
name a module that module may use (ARCHITECTURE.md, "Modules"). Fails naming each file, line and
include that crosses a layer, so a stray include is caught the day it is written.
Usage: check_layering.py SOURCE_DIR"""
import os
import re
import sys

# Who may include whom: io and theory stand alone; the engine (dem) and coarse-graining share
# only io; study sits above them; apps, tests and benchmarks above everything.
allowed = {
    "io": {"io"},
    "theory": {"theory"},
    "dem": {"dem", "io"},
    "coarsegrain": {"coarsegrain", "io"},
    "study": {"study", "dem", "coarsegrain", "theory", "io"},
}
modules = set(allowed) | {"apps", "tests", "bench"}
source = sys.argv[1]
include = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/')
crossings, files = [], 0
for module, may in allowed.items():
    for root, _, names in os.walk(os.path.join(source, module)):
        for name in names:
            if not name.endswith((".hpp", ".cpp", ".h")):
                continue
            path = os.path.join(root, name)
            files += 1
            for n, line in enumerate(open(path, encoding="utf-8"), 1):
                m = include.match(line)
                if m and m.group(1) in modules and m.group(1) not in may:
                    crossings.append(f"{os.path.relpath(path, source)}:{n}: {line.strip()} "
                                     f"({module} may include only {', '.join(sorted(may))})")
if files < 20:
    sys.exit(f"check_layering.py: only {files} source files under {source}: wrong directory?")
if crossings:
    print("layering crossed:\n  " + "\n  ".join(crossings))
    sys.exit(1)
print(f"layering holds in {files} files")

"""Runs the README's "Open your results in ..." blocks as written: every fenced block after a
`<!-- tested: NAME -->` line, `sh` through bash and `python` through /usr/bin/python3, in a
scratch directory where `granflow` is the built binary and data/ and tests/ are the
repository's. Each must exit 0; what they print is checked where another reading gives the
answer (ParaView's range of the area fraction against h5py's).
Usage: check_readme.py GRANFLOW_BINARY SOURCE_DIR WORKDIR"""
import os
import re
import shutil
import subprocess
import sys

import h5py
import numpy as np

binary, source, workdir = sys.argv[1:4]
shutil.rmtree(workdir, ignore_errors=True)
os.makedirs(os.path.join(workdir, "bin"))
os.symlink(os.path.abspath(binary), os.path.join(workdir, "bin", "granflow"))
for d in ("data", "tests"):
    os.symlink(os.path.join(source, d), os.path.join(workdir, d))
env = dict(os.environ, PATH=os.path.join(workdir, "bin") + os.pathsep + os.environ["PATH"])

readme = open(os.path.join(source, "README.md")).read()
blocks = re.findall(r"<!-- tested: (\w+) -->\n```(sh|python)\n(.*?)```", readme, re.S)
names = [b[0] for b in blocks]
failures = []
if names[:1] != ["setup"] or len(set(names)) != len(names):
    failures.append(f"blocks {names}: 'setup' first, each name once")
out = {}
for name, lang, code in blocks:
    cmd = ["bash", "-euo", "pipefail", "-c", code] if lang == "sh" else ["/usr/bin/python3", "-c", code]
    r = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True)
    out[name] = r.stdout
    if r.returncode != 0:
        failures.append(f"block '{name}' exited {r.returncode}:\n{r.stderr[-2000:]}")
for name in ("setup", "h5py", "paraview", "mdanalysis", "lammps"):
    if name not in out:
        failures.append(f"no tested block '{name}' in README.md")

if "paraview" in out and out["paraview"].strip():
    with h5py.File(os.path.join(workdir, "fields.h5")) as f:
        nu = f["fields/volume_fraction/mean"][:]
    got = [float(v) for v in re.findall(r"[-+0-9.e]+", out["paraview"].strip().splitlines()[-1])]
    if not np.allclose(got, [np.nanmin(nu), np.nanmax(nu)], rtol=1e-12, atol=0):
        failures.append(f"ParaView's range {got} is not h5py's {np.nanmin(nu)}, {np.nanmax(nu)}")
if "mdanalysis" in out and len(out["mdanalysis"].strip().splitlines()) != 3:
    failures.append(f"the MDAnalysis block printed {out['mdanalysis']!r}, not 3 frames")
if not os.path.exists(os.path.join(workdir, "from_gzip.h5")):
    failures.append("the LAMMPS block wrote no from_gzip.h5")

if failures:
    print("README blocks failed:\n  " + "\n  ".join(failures))
    sys.exit(1)
print(f"README: blocks {names} ran as written")

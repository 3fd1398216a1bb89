#!/usr/bin/env python3
"""scripts/dc_error_table.py on searches made up here, whose answers are known by hand: per speed
the reference is the stiffest setting (then the longest run), a change is d_c minus the
reference's with the two errors in quadrature, the cost is the runs' CPU times summed (their wall
time where a row has no CPU time, and counted as such).
Usage: check_dc_error_table.py SOURCE_DIR SCRATCH_DIR"""
import csv
import math
import os
import shutil
import subprocess
import sys

source, scratch = sys.argv[1], sys.argv[2]
shutil.rmtree(scratch, ignore_errors=True)
os.makedirs(scratch)


def search(name, dc, err, runs):
    d = os.path.join(scratch, name)
    os.makedirs(d)
    with open(os.path.join(d, "critical.csv"), "w") as f:
        f.write("inflow.speed_m_s,critical_exit_width_m,error,note\n")
        f.write(f"0,{dc},{err},\"\"\n")
    with open(os.path.join(d, "sweep.csv"), "w") as f:
        f.write("channel.exit_width_m,wall_time_s,cpu_time_s\n")
        for wall, cpu in runs:
            f.write(f"0.02,{wall},{cpu}\n")
    return d


dirs = [search("f100_T2_v0", 0.0206, 0.0001, [(60, 50), (120, 100)]),
        search("f30_T2_v0", 0.0203, 0.0003, [(90, 80), (200, "nan")]),
        search("f30_T5_v0", 0.0200, 0.0004, [(300, 240)])]
prefix = os.path.join(scratch, "table")
r = subprocess.run([sys.executable, os.path.join(source, "scripts", "dc_error_table.py"), prefix,
                    *dirs], capture_output=True, text=True)
if r.returncode != 0:
    sys.exit(f"dc_error_table.py failed:\n{r.stdout}{r.stderr}")
rows = {(float(x["f"]), float(x["T_s"])): x for x in csv.DictReader(open(prefix + ".csv"))}
failures = []


def expect(what, got, want, tol=1e-12):
    if not math.isclose(float(got), want, rel_tol=0, abs_tol=tol):
        failures.append(f"{what}: {got}, expected {want}")


ref = rows[(30.0, 5.0)]  # f = 30 is the stiffest; of its two, the 5 s runs
expect("reference's change", ref["change_m"], 0.0)
expect("reference's change error", ref["change_error_m"], 0.0)
expect("f=100 change", rows[(100.0, 2.0)]["change_m"], 0.0006)
expect("f=100 change error", rows[(100.0, 2.0)]["change_error_m"], math.hypot(0.0001, 0.0004))
expect("f=30, 2 s change", rows[(30.0, 2.0)]["change_m"], 0.0003)
expect("f=100 CPU", rows[(100.0, 2.0)]["cpu_s"], 150.0)
expect("f=30, 2 s cost (one run by wall time)", rows[(30.0, 2.0)]["cpu_s"], 280.0)
expect("runs by wall time", rows[(30.0, 2.0)]["wall_only_runs"], 1)
if "f = 30, T = 5 s" not in ref["reference"]:
    failures.append(f"reference named {ref['reference']!r}")
for ext in (".md", ".png"):
    if not os.path.getsize(prefix + ext) > 0:
        failures.append(f"{prefix + ext} is empty")
if failures:
    sys.exit("\n".join(failures))
print("dc_error_table.py: reference, changes, errors and costs as computed by hand")

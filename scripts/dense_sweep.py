#!/usr/bin/env python3
"""Dense-branch discharge rates from the engine, for a Beverloo fit.

Runs `granflow run` on the paper's scene in fixed-N mode (N = 800, the paper's dense runs) for a
list of exit sizes, and measures the steady outflow rate from the outflow log over the second
half of each run, with a standard error from 8 block averages (blocks of 0.05 s and longer are
much longer than the grain transit time through the exit, so the blocks are close to
independent). Writes a CSV with columns D_m, Q, sigma_Q for `granflow fit beverloo`.

Usage: scripts/dense_sweep.py BUILD_DIR OUT.csv [--exits 0.006,0.008,...] [--duration 1.2]
       [--stiffness-scale 100] [--speed 0]
"""
import argparse
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("build")
ap.add_argument("out")
ap.add_argument("--exits", default="0.006,0.007,0.008,0.009,0.010,0.012")
ap.add_argument("--duration", type=float, default=1.2)
ap.add_argument("--stiffness-scale", type=float, default=100)
ap.add_argument("--speed", type=float, default=0.0)
a = ap.parse_args()

binary = os.path.join(a.build, "apps", "granflow")
scene = os.path.join(os.path.dirname(__file__), "..", "data", "scenes", "huang2006.ini")
rows = []
with tempfile.TemporaryDirectory() as work:
    for exit_m in [float(x) for x in a.exits.split(",")]:
        out = os.path.join(work, f"D{exit_m}.h5")
        cmd = [binary, "run", scene, "-q", "-o", out,
               "--set", f"channel.exit_width_m={exit_m}",
               "--set", f"run.duration_s={a.duration}",
               "--set", f"contact.stiffness_scale={a.stiffness_scale}",
               "--set", f"inflow.speed_m_s={a.speed}",
               "--set", "output.frame_interval_s=0.1",
               "--set", "observers.energy_interval_s=0", "--set", "observers.contacts_interval_s=0"]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        with h5py.File(out, "r") as f:
            t = f["outflow_events/id/time"][:]
            counts = f["series/particle_count"] if "series/particle_count" in f else \
                f["observables/particle_count"]
            n = counts["value"][:]
        t0, t1 = a.duration / 2, a.duration
        edges = np.linspace(t0, t1, 9)
        counts = np.histogram(t, bins=edges)[0]
        rates = counts / np.diff(edges)
        q, sq = rates.mean(), rates.std(ddof=1) / np.sqrt(len(rates))
        dense = n[-1] >= 800
        print(f"D = {exit_m*1e3:.1f} mm: Q = {q:.1f} +- {sq:.1f} grains/s, N_end = {n[-1]:.0f}"
              f"{'' if dense else ' (N below 800: not dense, left out)'}", file=sys.stderr)
        if dense:
            rows.append((exit_m, q, max(sq, 1.0)))
with open(a.out, "w") as o:
    o.write(f"# granflow dense discharge, paper scene, fixed N = 800, v0 = {a.speed} m/s, "
            f"stiffness_scale = {a.stiffness_scale}, {a.duration} s runs, rate over the second half\n")
    o.write("D_m,Q,sigma_Q\n")
    for r in rows:
        o.write(f"{r[0]:.6g},{r[1]:.6g},{r[2]:.6g}\n")
print(f"wrote {len(rows)} rows to {a.out}", file=sys.stderr)

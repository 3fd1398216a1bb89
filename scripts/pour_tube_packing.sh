#!/bin/bash
# Pours the bench's 3D packing, data/bench/tube_poured_5000.csv: the experiment's tube
# (data/scenes/experiment3d.ini) closed at the bottom, filled by the scene's own inflow at
# v0 = 0 (as the 2D pile, data/bench/README.md) until 5000 beads are in, then left to settle
# to t = 0.4 s; the last frame's beads written as x,y,z,vx,vy,vz,wx,wy,wz (SI, 17 digits).
# Usage: scripts/pour_tube_packing.sh GRANFLOW OUT.csv  (about 7 min on one core)
set -euo pipefail
granflow=$1
out=$2
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
OMP_NUM_THREADS=1 "$granflow" run "$here/../data/scenes/experiment3d.ini" \
  --set channel.exit_width_m=0 --set inflow.speed_m_s=0 --set inflow.fixed_n=5000 \
  --set inflow.band_height_m=0.008 --set run.duration_s=0.4 \
  --set output.frame_interval_s=0.05 --set run.threads=1 --set output.file="$work/pour.h5"
/usr/bin/python3 - "$work/pour.h5" "$out" <<'PY'
import sys
import h5py
import numpy as np

with h5py.File(sys.argv[1], "r") as f:
    p = f["particles/all"]
    last = p["position/time"].shape[0] - 1
    x = p["position/value"][last]
    keep = ~np.isnan(x[:, 0])  # empty slots are NaN
    rows = np.hstack([x[keep], p["velocity/value"][last][keep],
                      p["angular_velocity/value"][last][keep]])
    t = p["position/time"][last]
np.savetxt(sys.argv[2], rows, delimiter=",", fmt="%.17g",
           header="x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s", comments="")
print(f"wrote {rows.shape[0]} beads at t = {t:.3f} s to {sys.argv[2]}")
PY

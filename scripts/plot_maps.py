#!/usr/bin/env python3
"""PNG maps of coarse-grained area fraction and speed (as the paper's Figs. 5 and 6) from a
`granflow cg` fields.h5: colour bar, axes in mm, the channel outline (walls and exit).

Usage: plot_maps.py FIELDS.h5 OUT_PREFIX [--width-mm 60] [--exit-mm 18] [--ymax-mm 100]
Writes OUT_PREFIX_density.png and OUT_PREFIX_speed.png and prints the key numbers (pile density
above the exit, minimum speed above the exit)."""
import argparse

import sys

import h5py
import numpy as np

try:
    import matplotlib
except ImportError:
    sys.exit("plot_maps.py needs matplotlib: bash scripts/install-deps.sh")

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("fields")
ap.add_argument("prefix")
ap.add_argument("--width-mm", type=float, default=None, help="default: from the source trajectory's scene, else 60")
ap.add_argument("--exit-mm", type=float, default=None, help="default: from the source trajectory's scene, else 18")
ap.add_argument("--ymax-mm", type=float, default=100)
a = ap.parse_args()

with h5py.File(a.fields, "r") as f:
    x = f["grid/x"][:] * 1e3
    y = f["grid/y"][:] * 1e3
    nu = f["fields/volume_fraction/mean"][:]
    speed = f["fields/speed/mean"][:]
    frames = int(f.attrs["frames"])
    t0, t1 = f.attrs["t_first_s"], f.attrs["t_last_s"]
    kernel, width = f.attrs["kernel"], f.attrs["width_m"]
    source = f.attrs.get("source", b"")
kernel = kernel.decode() if isinstance(kernel, bytes) else kernel
source = source.decode() if isinstance(source, bytes) else source

# Channel width and exit from the trajectory's own scene record, when it is a granflow file.
scene = {}
try:
    with h5py.File(source, "r") as t:
        for line in t["parameters/scene_resolved"][()].decode().splitlines():
            if "=" in line:
                k, v = line.split("=", 1)
                scene[k.strip()] = v.split("#")[0].strip()
except (OSError, KeyError, TypeError):
    pass
if a.width_mm is None:
    a.width_mm = float(scene.get("width_m", 0.06)) * 1e3
if a.exit_mm is None:
    a.exit_mm = float(scene.get("exit_width_m", 0.018)) * 1e3

sel = (y >= -10) & (y <= a.ymax_mm)
w, e = a.width_mm, a.exit_mm


def outline(ax):
    ax.plot([0, 0], [0, a.ymax_mm], "w-", lw=2)
    ax.plot([w, w], [0, a.ymax_mm], "w-", lw=2)
    ax.plot([0, (w - e) / 2], [0, 0], "w-", lw=3)
    ax.plot([(w + e) / 2, w], [0, 0], "w-", lw=3)


for name, data, label, cmap in (("density", nu, "area fraction", "viridis"),
                                ("speed", speed, "speed |V| (m/s)", "magma")):
    fig, ax = plt.subplots(figsize=(4, 6), dpi=120)
    m = ax.pcolormesh(x, y[sel], data[sel], shading="nearest", cmap=cmap)
    outline(ax)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_aspect("equal")
    ax.set_title(f"{label}\n{frames} frames, t = {t0:.2f}-{t1:.2f} s, {kernel} w = {width*1e3:.1f} mm", fontsize=8)
    fig.colorbar(m, ax=ax, label=label)
    fig.tight_layout()
    fig.savefig(f"{a.prefix}_{name}.png")
    plt.close(fig)

# Key numbers above the exit: the column |x - W/2| < D/2, 0 < y < 20 mm.
col = np.abs(x - w / 2) < e / 2
band = (y > 0) & (y < 20)
pile = np.nanmean(nu[np.ix_(band, col)])
sp = speed[:, col]
ymin_idx = np.nanargmin(np.where((y > 0)[:, None] & (y < a.ymax_mm)[:, None], sp, np.inf).min(axis=1))
print(f"mean area fraction above the exit (0-20 mm): {pile:.3f}")
print(f"minimum speed above the exit: {np.nanmin(sp[(y > 0) & (y < a.ymax_mm)]):.3f} m/s at y = {y[ymin_idx]:.1f} mm")
print(f"wrote {a.prefix}_density.png and {a.prefix}_speed.png")

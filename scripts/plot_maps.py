#!/usr/bin/env python3
"""PNG maps of the coarse-grained area (volume) fraction and speed, as the paper's Figs. 5 and 6,
from a `granflow cg` fields.h5: axes in mm, a colour bar as tall as the map, regions without
grains (NaN) in grey, and the channel's walls and exit from the geometry fields.h5 carries (a
granflow trajectory's channel record; a LAMMPS dump has none, and then no outline is drawn
unless --width-mm and --exit-mm give it).

Usage: plot_maps.py FIELDS.h5 OUT_PREFIX [--crop Y0:Y1] [--arrows] [--dpi N]
                    [--width-mm W --exit-mm D]
Writes OUT_PREFIX_area_fraction.png (3D: _volume_fraction) and OUT_PREFIX_speed.png, each with a
CSV beside it holding the plotted values (x_mm, y_mm, value: the figure's data for checks and
re-plotting), and prints the key numbers above the exit. 3D fields are shown on the grid plane
nearest the channel's mid-depth, stated on the figure; a tube's (fields.h5 holding axial_plane/)
in its axial plane, averaged over the azimuth and drawn mirrored about the axis."""
import argparse
import sys

import h5py
import numpy as np

from axial_plane import mirrored_axial_plane

try:
    import matplotlib
except ImportError:
    sys.exit("plot_maps.py needs matplotlib: bash scripts/install-deps.sh")

matplotlib.use("Agg")
import matplotlib.patheffects as pe  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.axes_grid1 import make_axes_locatable  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("fields")
ap.add_argument("prefix")
ap.add_argument("--crop", default=None,
                help="Y0:Y1, mm: the heights shown (default: the whole grid), stated on the figure")
ap.add_argument("--arrows", action="store_true", help="velocity arrows on the speed map")
ap.add_argument("--dpi", type=int, default=150)
ap.add_argument("--width-mm", type=float, default=None,
                help="channel width, for fields without a channel record (LAMMPS dumps)")
ap.add_argument("--exit-mm", type=float, default=None,
                help="exit width (centred), for fields without a channel record")
a = ap.parse_args()


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


with h5py.File(a.fields, "r") as f:
    dim = 3 if "z" in f["grid"] else 2
    x = f["grid/x"][:] * 1e3
    y = f["grid/y"][:] * 1e3
    nu = f["fields/volume_fraction/mean"][:]
    speed = f["fields/speed/mean"][:]
    vel = f["fields/velocity/mean"][:]
    frames = int(f.attrs["frames"])
    t0, t1 = f.attrs["t_first_s"], f.attrs["t_last_s"]
    kernel, width = text(f.attrs["kernel"]), f.attrs["width_m"]
    channel = {k: f.attrs[k] for k in ("channel_width_m", "channel_height_m", "exit_lo_x_m",
                                       "exit_hi_x_m", "exit_plane_y_m", "channel_depth_m")
               if k in f.attrs}
    plane_note = ""
    if "axial_plane" in f:
        x, y, nu, speed, vel = mirrored_axial_plane(f)
        plane_note = (f", axial plane (azimuthal average, annuli "
                      f"{f['axial_plane'].attrs['dr_m'] * 1e3:.2f} mm)")
    elif dim == 3:
        z = f["grid/z"][:]
        mid = 0.5 * channel["channel_depth_m"] if "channel_depth_m" in channel else 0.5 * (z[0] + z[-1])
        k = int(np.argmin(np.abs(z - mid)))
        nu, speed, vel = nu[k], speed[k], vel[k]
        plane_note = f", plane z = {z[k] * 1e3:.1f} mm"

# The outline: the file's channel record, else the options, else none.
if channel:
    walls = dict(w=channel["channel_width_m"] * 1e3, lo=channel["exit_lo_x_m"] * 1e3,
                 hi=channel["exit_hi_x_m"] * 1e3, y0=channel["exit_plane_y_m"] * 1e3,
                 top=channel["channel_height_m"] * 1e3)
    for opt, have in (("width_mm", walls["w"]), ("exit_mm", walls["hi"] - walls["lo"])):
        given = getattr(a, opt)
        if given is not None and abs(given - have) > 1e-6 * max(abs(have), 1):
            sys.exit(f"plot_maps.py: --{opt.replace('_', '-')} {given} disagrees with "
                     f"{a.fields}'s channel record ({have:g} mm)")
elif a.width_mm is not None and a.exit_mm is not None:
    walls = dict(w=a.width_mm, lo=0.5 * (a.width_mm - a.exit_mm), hi=0.5 * (a.width_mm + a.exit_mm),
                 y0=0.0, top=y[-1])
else:
    walls = None

y0, y1 = y[0], y[-1]
crop_note = "whole grid"
if a.crop:
    try:
        y0, y1 = (float(v) for v in a.crop.split(":"))
    except ValueError:
        sys.exit(f"plot_maps.py: --crop '{a.crop}': give Y0:Y1 in mm, e.g. 0:100")
    if not y1 > y0:
        sys.exit(f"plot_maps.py: --crop '{a.crop}': Y1 must exceed Y0")
    crop_note = f"y = {y0:g}-{y1:g} mm shown"
sel = (y >= y0) & (y <= y1)
if not sel.any():
    sys.exit(f"plot_maps.py: --crop '{a.crop}' holds no grid row (y = {y[0]:g}-{y[-1]:g} mm)")


def outline(ax):
    if walls is None:
        return
    halo = [pe.Stroke(linewidth=4, foreground="white"), pe.Normal()]
    top = min(walls["top"], y1)
    for xs, ys in (([0, 0], [walls["y0"], top]), ([walls["w"], walls["w"]], [walls["y0"], top]),
                   ([0, walls["lo"]], [walls["y0"]] * 2), ([walls["hi"], walls["w"]], [walls["y0"]] * 2)):
        ax.plot(xs, ys, color="black", lw=2, path_effects=halo, solid_capstyle="butt")


fraction = "volume fraction" if dim == 3 else "area fraction"
for name, data, label, cmap in ((fraction.replace(" ", "_"), nu, fraction, "viridis"),
                                ("speed", speed, "speed |V| (m/s)", "magma")):
    colours = plt.get_cmap(cmap).copy()
    colours.set_bad("0.55")  # no grains: grey, unlike either end of the scale
    height = 6.0 * min(1.0, max(0.35, (y1 - y0) / max(x[-1] - x[0], 1e-9) / 5))
    fig, ax = plt.subplots(figsize=(4.2, max(3.0, height)), dpi=a.dpi)
    m = ax.pcolormesh(x, y[sel], np.ma.masked_invalid(data[sel]), shading="nearest", cmap=colours)
    arrow_note = ""
    outline(ax)
    if name == "speed" and a.arrows:
        step_x, step_y = max(1, len(x) // 12), max(1, sel.sum() // 25)
        ys = np.nonzero(sel)[0][::step_y]
        u = vel[np.ix_(ys, range(0, len(x), step_x))]
        top = np.nanmax(np.hypot(u[..., 0], u[..., 1]))
        # The fastest arrow spans two arrow spacings (mm per m/s).
        ax.quiver(x[::step_x], y[ys], u[..., 0], u[..., 1], color="white", width=0.004,
                  angles="xy", scale_units="xy", scale=top / (2 * (x[step_x] - x[0]) if len(x) > step_x else 1))
        arrow_note = f"; arrows: velocity (longest {top:.2f} m/s)"
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_aspect("equal")
    ax.set_ylim(y[sel][0], y[sel][-1])
    ax.set_title(f"{label}\n{frames} frames, t = {t0:.2f}-{t1:.2f} s, {kernel} w = {width * 1e3:.1f} mm\n"
                 f"{crop_note}{plane_note}; grey: no grains{arrow_note}", fontsize=7)
    cax = make_axes_locatable(ax).append_axes("right", size="5%", pad=0.08)
    fig.colorbar(m, cax=cax, label=label)
    fig.tight_layout()
    fig.savefig(f"{a.prefix}_{name}.png")
    plt.close(fig)
    xx, yy = np.meshgrid(x, y[sel])
    np.savetxt(f"{a.prefix}_{name}.csv", np.column_stack([xx.ravel(), yy.ravel(), data[sel].ravel()]),
               delimiter=",", header="x_mm,y_mm," + name, comments="")

# Key numbers above the exit: the column over the exit, 0 < y < 20 mm above its plane.
if walls is not None:
    col = (x > walls["lo"]) & (x < walls["hi"])
    band = (y > walls["y0"]) & (y < walls["y0"] + 20)
    if col.any() and band.any():
        print(f"mean {fraction} above the exit (0-20 mm): {np.nanmean(nu[np.ix_(band, col)]):.3f}")
        above = (y > walls["y0"]) & sel
        if above.any() and np.isfinite(speed[np.ix_(above, col)]).any():
            print(f"minimum speed above the exit (shown heights): "
                  f"{np.nanmin(speed[np.ix_(above, col)]):.3f} m/s")
print(f"wrote {a.prefix}_{fraction.replace(' ', '_')}.png and {a.prefix}_speed.png (+ .csv)")

#!/usr/bin/env python3
"""Opens a granflow trajectory with h5py (an independent reader) and checks the H5MD 1.1 layout,
the varying-N convention and the units attributes. Usage: check_h5md.py GRANFLOW_BINARY WORKDIR"""
import os
import subprocess
import sys

import h5py
import numpy as np

binary, workdir = sys.argv[1], sys.argv[2]
os.makedirs(workdir, exist_ok=True)
out = os.path.join(workdir, "h5py_check.h5")
subprocess.run([binary, "run", "-q", "-o", out, "--set", "contact.stiffness_scale=100",
                "--set", "run.duration_s=0.35", "--set", "output.frame_interval_s=0.05",
                "--set", "observers.energy_interval_s=0.05", "--set", "output.contacts=true"],
               check=True, stdout=subprocess.DEVNULL)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


with h5py.File(out, "r") as f:
    check(list(f["h5md"].attrs["version"]) == [1, 1], "h5md version 1.1")
    check("name" in f["h5md/author"].attrs and "name" in f["h5md/creator"].attrs, "author/creator")
    check("granflow" in f["h5md/modules"] and "units" in f["h5md/modules"], "modules")
    check(f["h5md"].attrs["granflow_status"] == b"complete", "status complete")
    box = f["particles/all/box"]
    check(box.attrs["dimension"] == 2, "box dimension")
    pos = f["particles/all/position"]
    nframes = pos["value"].shape[0]
    check(nframes == 8, f"8 frames (0, 0.05, ..., 0.35), got {nframes}")
    # The units module: variable-length strings (h5py returns them as str).
    check(pos["value"].attrs["unit"] == "m", "position unit")
    check(f["particles/all/velocity/value"].attrs["unit"] == "m s-1", "velocity unit")
    check(f["particles/all/position/time"].attrs["unit"] == "s", "time unit")
    check(h5py.check_string_dtype(pos["value"].attrs.get_id("unit").dtype).length is None,
          "unit is a variable-length string")
    check(np.allclose(pos["time"][:], np.arange(nframes) * 0.05, atol=1e-9), "frame times")
    # step/time are hard links shared by all elements
    for name in ("velocity", "angular_velocity", "radius", "mass", "id"):
        check(f[f"particles/all/{name}/step"].id == pos["step"].id or
              h5py.h5o.get_info(f[f"particles/all/{name}/step"].id).addr ==
              h5py.h5o.get_info(pos["step"].id).addr, f"{name}/step hard-linked")
    ids = f["particles/all/id/value"][:]
    x = pos["value"][:]
    counts = (ids >= 0).sum(axis=1)
    check(counts[0] == 0 and counts[-1] > 500, f"counts grow from 0: {counts}")
    check(np.isnan(x[ids < 0]).all(), "empty slots are NaN")
    check(np.isfinite(x[ids >= 0]).all(), "occupied slots finite")
    inside = x[-1][ids[-1] >= 0]
    check((inside[:, 0] >= 0).all() and (inside[:, 0] <= 0.06).all(), "grains inside walls")
    check((inside[:, 1] <= 0.3).all() and (inside[:, 1] >= -0.01).all(), "grains below lid")
    # Energies every 0.05 s = the frame interval: observables/, a row at each frame's step.
    # Counts and outflow every 0.01 s (the default): series/, their own steps.
    for name in ("kinetic_energy", "energy_dissipated"):
        check(name in f["observables"] and
              np.array_equal(f[f"observables/{name}/step"][:], pos["step"][:]),
              f"observable {name} at the frames")
        check(h5py.check_string_dtype(
            f[f"observables/{name}/value"].attrs.get_id("unit").dtype).length is None,
            f"observable {name}: unit is a variable-length string")
    for name in ("outflow_rate", "particle_count"):
        check(name in f["series"] and name not in f["observables"] and
              len(f[f"series/{name}/value"]) == 35, f"series {name}: 35 rows (every 0.01 s)")
    # The box as a time-dependent element, a diagonal 2 x 2 row per frame.
    edges = f["particles/all/box/edges/value"][:]
    check(edges.shape == (nframes, 2, 2) and np.allclose(edges[:, 0, 0], 0.06) and
          np.all(edges[:, 0, 1] == 0), f"box edges per frame: {edges.shape}")
    # One row per removed grain, an H5MD element each for id and velocity (shared step/time).
    ev = f["outflow_events"]
    check(set(ev["id"]) == {"step", "time", "value"} and
          set(ev["velocity"]) == {"step", "time", "value"}, "outflow events are H5MD elements")
    check(len(ev["id/value"]) == len(ev["velocity/value"]) == len(ev["id/time"]) and
          (ev["velocity/value"][:, 1] < 0).all(), "outflow events: a downward velocity a row")
    e = f["observables/energy_dissipated/value"][:]
    check((e >= -1e-9 * abs(e).max()).all(), "dissipated energy is non-negative")
    check(np.all(np.diff(e) >= -1e-9 * abs(e).max()), "dissipated energy never decreases")
    c = f["contacts"]
    check(len(c["offset"]) == nframes and c["force"].shape[1] == 2, "contacts per frame")
    # Independent count of the last frame's grain-grain overlaps from positions and radii.
    live = ids[-1] >= 0
    xy, rad = x[-1][live], f["particles/all/radius/value"][-1][live]
    dist = np.sqrt(((xy[:, None, :] - xy[None, :, :]) ** 2).sum(-1))
    overl = (dist < rad[:, None] + rad[None, :]) & np.triu(np.ones_like(dist, bool), 1)
    k0, k1 = c["offset"][-1], c["offset"][-1] + c["count"][-1]
    pairs = int((c["other"][k0:k1] >= 0).sum())
    check(pairs == int(overl.sum()), f"grain-grain contacts {pairs} = overlapping pairs {int(overl.sum())}")
    # The channel as typed attributes: W = 60 mm, L = 300 mm, the 18 mm exit centred at y = 0.
    p = f["parameters"].attrs
    check(p["channel_dimension"] == 2 and p["channel_width_m"] == 0.06 and
          p["channel_height_m"] == 0.3 and p["exit_plane_y_m"] == 0 and
          np.isclose(p["exit_lo_x_m"], 0.021) and np.isclose(p["exit_hi_x_m"], 0.039),
          f"channel attributes {dict(p)}")
    text = f["parameters/scene_resolved"][()].decode()
    check("stiffness_scale = 100" in text, "resolved scene records the override")

# Coarse-grain the same trajectory and read fields.h5 back with h5py.
fields = os.path.join(workdir, "h5py_fields.h5")
subprocess.run([binary, "cg", out, "-o", fields, "--from", "0.2", "--width", "0.001"], check=True,
               stdout=subprocess.DEVNULL)
check(os.path.exists(os.path.join(workdir, "h5py_fields.xdmf")), "xdmf written beside fields.h5")
with h5py.File(fields, "r") as f:
    nu = f["fields/volume_fraction/mean"][:]
    check(nu.shape == (len(f["grid/y"]), len(f["grid/x"])), "field shape [ny][nx]")
    check(f["fields/granular_temperature"].attrs["unit"] == b"m2 s-2", "temperature unit")
    check(0 < np.nanmax(nu) < 1, f"area fraction in (0, 1): max {np.nanmax(nu)}")
    check(f.attrs["frames"] == 4, f"frames in [0.2, 0.35] s: {f.attrs['frames']}")
    check("stress" in f["fields"] and "wall_force_density" in f["fields"], "contact stress from contacts")
    s = f["fields/stress/mean"][:]
    check(s.shape[-2:] == (2, 2), "stress is a 2x2 tensor per point")
# Maps of the same fields (cg --maps, scripts/plot_maps.py): each PNG 4.2 in x 150 dpi wide, and
# the CSV beside it holds what was drawn: fields.h5's values on its grid (the whole grid).
import struct  # noqa: E402
maps = os.path.join(workdir, "maps")
subprocess.run([binary, "cg", out, "-o", fields, "--from", "0.2", "--maps", maps], check=True,
               stdout=subprocess.DEVNULL)
with h5py.File(fields, "r") as f:
    want = {"area_fraction": f["fields/volume_fraction/mean"][:],
            "speed": f["fields/speed/mean"][:]}
    gx, gy = f["grid/x"][:] * 1e3, f["grid/y"][:] * 1e3
    check(f.attrs["exit_lo_x_m"] == 0.021 or np.isclose(f.attrs["exit_lo_x_m"], 0.021),
          "fields.h5 carries the channel record")
for name, values in want.items():
    png = open(f"{maps}_{name}.png", "rb").read(24)
    w, h = struct.unpack(">II", png[16:24])
    check(png[:8] == b"\x89PNG\r\n\x1a\n" and w == 630 and h >= 450, f"{name}.png {w} x {h}")
    drawn = np.loadtxt(f"{maps}_{name}.csv", delimiter=",", skiprows=1)
    xx, yy = np.meshgrid(gx, gy)
    check(drawn.shape == (values.size, 3) and np.allclose(drawn[:, 0], xx.ravel()) and
          np.allclose(drawn[:, 1], yy.ravel()) and
          np.allclose(drawn[:, 2], values.ravel(), equal_nan=True, rtol=1e-15, atol=0),
          f"{name}.csv holds fields.h5's values")
# A 3D field: drawn on the plane nearest mid-depth, as its CSV shows.
lmp = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data/lammps_2d/falling.dump")
f3 = os.path.join(workdir, "fields3d.h5")
subprocess.run([binary, "cg", lmp, "--dt", "4e-7", "--dimension", "3", "--spacing",
                "0.002,0.002,0.0005", "-o", f3], check=True, stdout=subprocess.DEVNULL)
r3 = subprocess.run(["/usr/bin/python3", os.path.join(os.path.dirname(binary), "plot_maps.py"), f3,
                     os.path.join(workdir, "maps3d"), "--crop", "0:40"], capture_output=True, text=True)
check(r3.returncode == 0, f"3D maps: {r3.stderr[-500:]}")
if r3.returncode == 0:
    with h5py.File(f3, "r") as f:
        z, y3 = f["grid/z"][:], f["grid/y"][:] * 1e3
        k = int(np.argmin(np.abs(z - 0.5 * (z[0] + z[-1]))))
        plane = f["fields/volume_fraction/mean"][k][(y3 >= 0) & (y3 <= 40)]
    drawn = np.loadtxt(os.path.join(workdir, "maps3d_volume_fraction.csv"), delimiter=",", skiprows=1)
    check(np.allclose(drawn[:, 2], plane.ravel(), equal_nan=True, rtol=1e-15, atol=0),
          "3D map: the mid-depth plane, cropped to y = 0-40 mm")
# Running window: [0.2, 0.3] and [0.25, 0.35] s, frames every 0.05 s, ends included.
series = os.path.join(workdir, "series.h5")
subprocess.run([binary, "cg", out, "-o", series, "--from", "0.2", "--window", "0.1", "--stride", "0.05"],
               check=True, stdout=subprocess.DEVNULL)
for k in (0, 1):
    with h5py.File(os.path.join(workdir, f"series_{k:04d}.h5"), "r") as f:
        check(f.attrs["frames"] == 3, f"window {k}: 3 frames, got {f.attrs['frames']}")
        check(abs(f.attrs["t_first_s"] - (0.2 + 0.05 * k)) < 1e-6, f"window {k} start")
check(not os.path.exists(os.path.join(workdir, "series_0002.h5")), "no third window")
check("Temporal" in open(os.path.join(workdir, "series_series.xdmf")).read(), "temporal xdmf")
# The coarse-graining ladder: the reference row has zero difference, others a finite one.
ladder = os.path.join(workdir, "cg_ladder.csv")
subprocess.run([binary, "convergence", "cg", out, "--widths", "0.001,0.002", "--windows", "0.15,0.1",
                "--csv", ladder], check=True, stdout=subprocess.DEVNULL)
rows = [line.split(",") for line in open(ladder).read().splitlines()[1:]]
check(len(rows) == 4 and float(rows[0][4]) == 0 and float(rows[1][4]) > 0, f"cg ladder rows {rows}")
check(int(rows[2][3]) == 4 and int(rows[3][3]) == 3, "window ladder frame counts (0.15 s: 4, 0.1 s: 3)")
bad = subprocess.run([binary, "cg", out, "--width", "-1", "-o", fields + ".bad"], capture_output=True, text=True)
check(bad.returncode == 2 and "width" in bad.stderr, "negative width refused")
check(not os.path.exists(fields + ".bad"), "no file for a refused run")

if failures:
    print("FAILED:", *failures, sep="\n  ")
    sys.exit(1)
print("h5py check: all passed")

#!/usr/bin/env python3
"""Figures and summary of a `granflow study` directory (apps/cmd_study.cpp runs this).

usage: plot_study.py DIR [--wall-s S] [--command TEXT] [--study FILE] [--maps-exit D]
                     [--grain-mass-kg M] [--tube-length-g G]

Reads DIR/critical/critical.csv and the runs of DIR/critical/sweep.csv (granflow critical) and,
when there, DIR/discharge/sweep.csv (granflow sweep), and writes, in DIR:
  fig4_outflow_against_exit.png  steady outflow against exit width for each insertion speed,
                                 dilute filled, dense open, undecided as x, error bars one
                                 standard error, d_c of each speed as a dashed line (the paper's
                                 Fig. 4)
  fig3_dc_against_arrival.png    d_c against the arrival speed sqrt(v0^2 + 2 g L), simulated
                                 with its error and the calibrated pile-height model's (Fig. 3)
  fig5_density_maps.png,         with [maps] in the study: area fraction and speed over the exit,
  fig6_speed_maps.png            one panel per speed (the fastest first, as the paper), one colour
                                 scale, walls and exit drawn, y up to 100 mm (a tube: its axial
                                 plane, the azimuthal average mirrored about the axis, volume
                                 fraction, the whole tube)
  summary.md                     the d_c table, the dense outflow at each exit against speed,
                                 the wall time and the command
The numbers behind the figures are the two CSV files themselves.
"""
import argparse
import csv
import glob
import math

import numpy as np
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from axial_plane import mirrored_axial_plane  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def guard_stopped(row):
    return row.get("run_status") == "stopped by the stability guard"


def number(text):
    return float(text) if text not in ("", None) else math.nan


def map_planes(f):
    """x, y (mm), fraction and speed of a fields file: its own 2D grid, or a tube's axial plane
    mirrored about the axis (granflow cg writes axial_plane/ for a tube's trajectory)."""
    if "axial_plane" in f:
        return mirrored_axial_plane(f)[:4]
    return (f["grid/x"][:] * 1e3, f["grid/y"][:] * 1e3, f["fields/volume_fraction/mean"][:],
            f["fields/speed/mean"][:])


def plot_maps(paths, exit_mm, out_dir, named, ymax_mm=100.0):
    """The paper's Figs. 5-6: the maps of each speed side by side on one colour scale, the walls
    and exit from each fields file's channel record (granflow cg copies it from the run), no-grain
    regions grey."""
    import h5py
    import matplotlib.patheffects as pe
    fields = []
    tube = False
    for p in paths:
        with h5py.File(p, "r") as f:
            x, y, nu, speed = map_planes(f)
            tube = tube or "axial_plane" in f
            walls = None
            if "exit_lo_x_m" in f.attrs:
                walls = (f.attrs["channel_width_m"] * 1e3, f.attrs["exit_lo_x_m"] * 1e3,
                         f.attrs["exit_hi_x_m"] * 1e3, f.attrs["exit_plane_y_m"] * 1e3)
                ymax_mm = min(ymax_mm, f.attrs["channel_height_m"] * 1e3)
            fields.append((os.path.basename(p)[len("fields_v"):-3], x, y, nu, speed, walls))
    halo = [pe.Stroke(linewidth=4, foreground="white"), pe.Normal()]
    fraction = "volume fraction (axial plane)" if tube else "area fraction"
    for name, index, label, cmap in (("fig5_density_maps", 3, fraction, "viridis"),
                                     ("fig6_speed_maps", 4, "speed |V| (m/s)", "magma")):
        colours = plt.get_cmap(cmap).copy()
        colours.set_bad("0.55")
        top = max(float(np.nanmax(fd[index][(fd[2] >= 0) & (fd[2] <= ymax_mm)])) for fd in fields)
        fig, axes = plt.subplots(1, len(fields), figsize=(3.0 * len(fields) + 1, 5.2),
                                 sharey=True, squeeze=False)
        for ax, (v, x, y, nu, speed, walls) in zip(axes[0], fields):
            sel = (y >= 0) & (y <= ymax_mm)
            data = (nu, speed)[index - 3]
            m = ax.pcolormesh(x, y[sel], np.ma.masked_invalid(data[sel]), shading="nearest",
                              cmap=colours, vmin=0, vmax=top)
            if walls is not None:
                w, lo, hi, y0 = walls
                for xs, ys in (([0, 0], [y0, ymax_mm]), ([w, w], [y0, ymax_mm]),
                               ([0, lo], [y0, y0]), ([hi, w], [y0, y0])):
                    ax.plot(xs, ys, color="black", lw=2, path_effects=halo)
            ax.set_title(named(v))
            ax.set_xlabel("x (mm)")
            ax.set_aspect("equal")
        axes[0][0].set_ylabel("y (mm)")
        fig.colorbar(m, ax=axes[0].tolist(), label=label, shrink=0.8)
        fig.suptitle(f"D = {exit_mm:g} mm, the lowest {ymax_mm:g} mm of the channel; grey: no grains",
                     fontsize=10)
        fig.savefig(os.path.join(out_dir, name + ".png"), dpi=140)
        plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--wall-s", type=float, default=math.nan)
    ap.add_argument("--command", default="")
    ap.add_argument("--study", default="")
    ap.add_argument("--maps-exit", type=float, default=None, help="exit width of the maps, m")
    ap.add_argument("--grain-mass-kg", type=float, default=None,
                    help="one grain's mass: the outflow is then also drawn and tabled in g/s "
                         "(the experiment's unit, Huang et al. 2006 Fig. 2)")
    ap.add_argument("--tube-length-g", type=float, default=None,
                    help="gravity, m/s^2: name each speed by the tube length L whose free fall "
                         "from rest gives its arrival speed, L = arrival^2 / (2 g) (the "
                         "experiment's tubes, Huang et al. 2006 Fig. 2)")
    a = ap.parse_args()
    runs = read(os.path.join(a.dir, "critical", "sweep.csv"))
    discharge = os.path.join(a.dir, "discharge", "sweep.csv")
    if os.path.exists(discharge):
        seen = {(r["inflow.speed_m_s"], r["channel.exit_width_m"], r["seed"]) for r in runs}
        runs += [r for r in read(discharge)
                 if (r["inflow.speed_m_s"], r["channel.exit_width_m"], r["seed"]) not in seen]
    crit = read(os.path.join(a.dir, "critical", "critical.csv"))
    speeds = sorted({r["inflow.speed_m_s"] for r in runs}, key=float)
    colours = dict(zip(speeds, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    dc = {r["inflow.speed_m_s"]: r for r in crit}

    def named(v):
        """How a speed is named: v0, or for a tube the length L of its free fall."""
        if a.tube_length_g and v in dc:
            arrival = number(dc[v]["arrival_m_s"])
            return f"L = {100 * arrival ** 2 / (2 * a.tube_length_g):.0f} cm"
        return f"v0 = {v} m/s"

    # Grains/s, or g/s with a grain's mass.
    unit = 1e3 * a.grain_mass_kg if a.grain_mass_kg else 1.0
    unit_name = "g/s" if a.grain_mass_kg else "grains/s"

    def shown(q):
        return f"{q:.2f}" if a.grain_mass_kg else f"{q:.0f}"
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    inflow = None
    for v in speeds:
        # A run the stability guard stopped has no outflow to show (the table names it).
        rows = sorted((r for r in runs if r["inflow.speed_m_s"] == v and not guard_stopped(r)),
                      key=lambda r: float(r["channel.exit_width_m"]))
        for state, face, marker in (("dilute", colours[v], "o"), ("dense", "none", "o"),
                                    ("undecided", colours[v], "x")):
            sel = [r for r in rows if r["state"] == state]
            if not sel:
                continue
            ax.errorbar([1e3 * float(r["channel.exit_width_m"]) for r in sel],
                        [unit * float(r["outflow_per_s"]) for r in sel],
                        yerr=[unit * float(r["outflow_stderr_per_s"]) for r in sel], fmt=marker,
                        mfc=face, mec=colours[v], ecolor=colours[v], ms=6, capsize=2,
                        label=f"{named(v)}, {state}")
        ax.plot([1e3 * float(r["channel.exit_width_m"]) for r in rows],
                [unit * float(r["outflow_per_s"]) for r in rows], "-", color=colours[v], lw=0.6)
        if v in dc and dc[v]["critical_exit_width_m"]:
            ax.axvline(1e3 * float(dc[v]["critical_exit_width_m"]), ls="--", color=colours[v],
                       lw=1)
        inflow = max(float(r["inflow_achieved_per_s"]) for r in rows)
    if inflow:
        ax.axhline(unit * inflow, color="grey", lw=0.8, ls=":",
                   label=f"inflow {unit * inflow:.4g} {unit_name}")
    ax.set_xlabel("exit width D (mm)")
    ax.set_ylabel(f"steady outflow Q ({unit_name})")
    ax.set_title("Outflow against exit width (dashed: d_c of each speed)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(a.dir, "fig4_outflow_against_exit.png"), dpi=150)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5.4, 4.2))
    sim = [r for r in crit if r["critical_exit_width_m"]]
    ax.errorbar([float(r["arrival_m_s"]) for r in sim],
                [1e3 * float(r["critical_exit_width_m"]) for r in sim],
                yerr=[1e3 * float(r["error"]) for r in sim], fmt="o", capsize=3,
                label="simulated (bisection)")
    # A model whose maximum lies outside the pile heights its frames sampled predicts nothing
    # (granflow critical's note says so): drawn apart, not as a prediction.
    outside = "outside the sampled pile heights"
    pred = [r for r in crit if r["predicted"] and outside not in r["note"]]
    if pred:
        ax.errorbar([float(r["arrival_m_s"]) for r in pred],
                    [1e3 * float(r["predicted"]) for r in pred],
                    yerr=[1e3 * float(r["predicted_error"]) for r in pred], fmt="s", mfc="none",
                    capsize=3, label="pile-height model, calibrated at the dense end")
    unsampled = [r for r in crit if r["predicted"] and outside in r["note"]]
    if unsampled:
        ax.plot([float(r["arrival_m_s"]) for r in unsampled],
                [1e3 * float(r["predicted"]) for r in unsampled], "x", color="0.6",
                label="model with its maximum outside the sampled piles (not a result)")
    ax.set_xlabel("arrival speed sqrt(v0^2 + 2 g L) (m/s)")
    ax.set_ylabel("critical exit width d_c (mm)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(a.dir, "fig3_dc_against_arrival.png"), dpi=150)
    plt.close(fig)

    maps = sorted(glob.glob(os.path.join(a.dir, "maps", "fields_v*.h5")),
                  key=lambda p: -float(os.path.basename(p)[len("fields_v"):-3]))
    if maps and a.maps_exit:
        plot_maps(maps, a.maps_exit * 1e3, a.dir, named)

    out = ["# granflow study summary", ""]
    if a.command:
        out += ["Made by:", "", "```sh", a.command, "```", ""]
    if a.study:
        out += [f"Study file: `{a.study}`.", ""]
    if not math.isnan(a.wall_s):
        out += [f"Wall time of this invocation: {a.wall_s:.0f} s (runs reused from an earlier "
                "invocation cost nothing here).", ""]
    core_s = sum(float(r["wall_time_s"]) for r in runs)
    out += [f"The {len(runs)} runs' own wall times sum to {core_s / 60:.1f} core-minutes "
            f"({core_s / 120:.1f} min on 2 cores at one run per core).", ""]
    # The CPU time is the cost whatever else ran beside the runs; tables before sitting 20
    # (2026-12-21) have no such column, and a run continued from an older checkpoint has NaN.
    cpu = [float(r.get("cpu_time_s") or "nan") for r in runs]
    if cpu and not any(math.isnan(c) for c in cpu):
        out += [f"Their CPU times sum to {sum(cpu) / 60:.1f} core-minutes.", ""]
    elif cpu and not all(math.isnan(c) for c in cpu):
        known = [c for c in cpu if not math.isnan(c)]
        out += [f"The CPU time is recorded for {len(known)} of them: "
                f"{sum(known) / 60:.1f} core-minutes.", ""]
    out += ["## Critical exit width", "",
            "| v0 (m/s) | arrival (m/s) | simulated d_c (mm) | predicted d_c (mm) | model Q_max at "
            "the dense end (1/s) | runs | note |", "|---|---|---|---|---|---|---|"]
    for r in crit:
        def mm(x, e):
            return f"{1e3 * number(x):.2f} ± {1e3 * number(e):.2f}" if x else "-"
        out.append(f"| {r['inflow.speed_m_s']} | {number(r['arrival_m_s']):.2f} | "
                   f"{mm(r['critical_exit_width_m'], r['error'])} | "
                   f"{mm(r['predicted'], r['predicted_error'])} | "
                   f"{number(r['model_q_max_per_s']):.0f} | {r['runs']} | {r['note']} |")
    out += ["", f"## Outflow at each exit ({unit_name}; state)", "",
            "| D (mm) | " + " | ".join(named(v) for v in speeds) + " |",
            "|---" * (len(speeds) + 1) + "|"]
    exits = sorted({r["channel.exit_width_m"] for r in runs}, key=float)
    for d in exits:
        cells = []
        for v in speeds:
            sel = [r for r in runs if r["channel.exit_width_m"] == d and r["inflow.speed_m_s"] == v]
            cells.append("; ".join("stopped by the stability guard" if guard_stopped(r) else
                                   f"{shown(unit * float(r['outflow_per_s']))} ± "
                                   f"{shown(unit * float(r['outflow_stderr_per_s']))} "
                                   f"{r['state']}"
                                   for r in sel) or "-")
        # As many digits as the exit has (the 3D study searches to 0.25 mm: 4.75, not 4.8).
        out.append(f"| {1e3 * float(d):.6g} | " + " | ".join(cells) + " |")
    out += ["", "Figures: `fig4_outflow_against_exit.png`, `fig3_dc_against_arrival.png`, "
            "`fig5_density_maps.png` and `fig6_speed_maps.png` (when the study names a maps exit), "
            "`fig_pile_v*.png` (the exit's state and outflow against the pile height in the run "
            "at each search's dense end, with the fitted laws; the numbers in "
            "`fig_pile_v*.png.samples.csv` and `.curves.csv`). Every run: `critical/sweep.csv` "
            "(and `discharge/sweep.csv` when the study names exits).", ""]
    with open(os.path.join(a.dir, "summary.md"), "w") as f:
        f.write("\n".join(out))
    print(f"plot_study: wrote the figures and summary.md in {a.dir}", file=sys.stderr)


if __name__ == "__main__":
    main()

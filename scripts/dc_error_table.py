#!/usr/bin/env python3
"""The error of d_c against its cost (issue 13), from the searches of scripts/dc_error_table.sh.

usage: dc_error_table.py OUT_PREFIX DIR [DIR ...]

Each DIR is one `granflow critical` search named f{F}_T{T}_v{V} (softening F, run length T s,
speed V m/s; a suffix _s{N} may tell searches of several seeds apart, whose count the table
takes from critical.csv), holding critical.csv and sweep.csv. For each speed the reference is the stiffest
setting there (smallest F; of those the longest T): every other setting's d_c is compared with
it. Cost: the search's CPU time (sweep.csv's cpu_time_s, summed over its runs), which does not
depend on what else ran on the machine; where a run lacks it, its wall time stands in and the
table says so. Writes OUT_PREFIX.csv, OUT_PREFIX.md and OUT_PREFIX.png (the change of d_c,
signed, with its combined error, against the CPU time on a log axis, one panel per speed).
"""
import csv
import math
import os
import re
import sys


def setting_of(path):
    m = re.fullmatch(r"f([0-9.]+)_T([0-9.]+)_v([0-9.]+)(_s[0-9]+)?",
                     os.path.basename(os.path.normpath(path)))
    if not m:
        sys.exit(f"dc_error_table.py: '{path}': expected a directory named f{{F}}_T{{T}}_v{{V}}"
                 " (and optionally _s{SEEDS})")
    return float(m.group(1)), float(m.group(2)), float(m.group(3))


def read_search(path):
    f, t, v = setting_of(path)
    crit = list(csv.DictReader(open(os.path.join(path, "critical.csv"))))
    if len(crit) != 1:
        sys.exit(f"dc_error_table.py: {path}/critical.csv: expected one row, found {len(crit)}")
    c = crit[0]
    runs = list(csv.DictReader(open(os.path.join(path, "sweep.csv"))))
    cpu, wall_only = 0.0, 0
    for r in runs:
        x = float(r.get("cpu_time_s") or "nan")
        if math.isnan(x):
            x, wall_only = float(r["wall_time_s"]), wall_only + 1
        cpu += x
    dc = float(c["critical_exit_width_m"]) if c["critical_exit_width_m"] else math.nan
    err = float(c["error"]) if c["error"] else math.nan
    return {"f": f, "T_s": t, "v0_m_s": v, "dc_m": dc, "dc_error_m": err,
            "seeds": c.get("seeds_used", ""), "runs": len(runs),
            "cpu_s": cpu, "wall_only_runs": wall_only, "note": c.get("note", "")}


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    prefix, dirs = sys.argv[1], sys.argv[2:]
    rows = [read_search(d) for d in dirs]
    for v in sorted({r["v0_m_s"] for r in rows}):
        here = [r for r in rows if r["v0_m_s"] == v and not math.isnan(r["dc_m"])]
        if not here:
            continue
        ref = min(here, key=lambda r: (r["f"], -r["T_s"]))
        for r in rows:
            if r["v0_m_s"] != v:
                continue
            r["reference"] = f"f = {ref['f']:g}, T = {ref['T_s']:g} s"
            r["change_m"] = r["dc_m"] - ref["dc_m"]
            # Independent searches: their errors add in quadrature (zero against itself).
            r["change_error_m"] = (0.0 if r is ref
                                   else math.hypot(r["dc_error_m"], ref["dc_error_m"]))
    rows.sort(key=lambda r: (r["v0_m_s"], -r["f"], r["T_s"]))
    fields = ["v0_m_s", "f", "T_s", "seeds", "dc_m", "dc_error_m", "reference", "change_m",
              "change_error_m", "runs", "cpu_s", "wall_only_runs", "note"]
    with open(prefix + ".csv", "w", newline="") as out:
        w = csv.DictWriter(out, fieldnames=fields, extrasaction="ignore", lineterminator="\n")
        w.writeheader()
        w.writerows(rows)

    md = ["| v0 (m/s) | softening f | run length (s) | seeds | d_c (mm) | change against the "
          "reference (mm) | runs | CPU time of the search (core-min) |",
          "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        dc = (f"{1e3 * r['dc_m']:.2f} ± {1e3 * r['dc_error_m']:.2f}"
              if not math.isnan(r["dc_m"]) else "- (" + r["note"] + ")")
        ch = ("reference" if r.get("change_error_m") == 0.0 else
              f"{1e3 * r['change_m']:+.2f} ± {1e3 * r['change_error_m']:.2f}"
              if "change_m" in r and not math.isnan(r["change_m"]) else "-")
        cost = f"{r['cpu_s'] / 60:.1f}" + (f" ({r['wall_only_runs']} by wall time)"
                                           if r["wall_only_runs"] else "")
        md.append(f"| {r['v0_m_s']:g} | {r['f']:g} | {r['T_s']:g} | {r['seeds']} | {dc} | {ch} | "
                  f"{r['runs']} | {cost} |")
    open(prefix + ".md", "w").write("\n".join(md) + "\n")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    # One panel per speed, the change against the reference signed with its combined error as
    # a bar, against the search's CPU time on a log axis. Signed and linear rather than
    # |change| on a log axis: where the changes sit within their errors, and some are zero, a
    # log axis hides that. Panels, not one axes: searches of two speeds cost about the same and
    # their labels fell on each other.
    speeds = sorted({r["v0_m_s"] for r in rows})
    fig, axes = plt.subplots(1, len(speeds), figsize=(3.6 * len(speeds), 5.0), sharey=True,
                             squeeze=False)
    refs = dict(sorted({(r["v0_m_s"], r.get("reference", "")) for r in rows}))
    for ax, v, marker in zip(axes[0], speeds, "os^D"):
        pts = sorted((r for r in rows if r["v0_m_s"] == v and "change_m" in r
                      and not math.isnan(r["change_m"])), key=lambda r: r["cpu_s"])
        if pts:
            x = [r["cpu_s"] / 60 for r in pts]
            y = [1e3 * r["change_m"] for r in pts]
            e = [1e3 * (r["change_error_m"] if r["change_error_m"] > 0 else r["dc_error_m"])
                 for r in pts]
            ax.errorbar(x, y, yerr=e, fmt=marker, capsize=3, color="C0")
            # A number beside each point and the settings listed under the panel: searches of
            # about the same cost sit side by side and their full labels fell on each other.
            key = []
            for k, (r, xi, yi) in enumerate(zip(pts, x, y), start=1):
                seeds = f", {r['seeds']} seeds" if str(r["seeds"]) not in ("", "1") else ""
                ax.annotate(str(k), (xi, yi), fontsize=7, xytext=(4, 2),
                            textcoords="offset points")
                key.append(f"{k}: f = {r['f']:g}, {r['T_s']:g} s{seeds}")
            ax.text(0.02, -0.2, "\n".join(key), transform=ax.transAxes, fontsize=7, va="top")
        ax.axhline(0, color="grey", lw=0.8)
        ax.set_xscale("log")
        ax.set_xlabel("CPU time of the search (core-minutes)")
        ax.set_title(f"v0 = {v:g} m/s; reference {refs.get(v, '')}", fontsize=7)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("d_c minus the reference's (mm)")
    fig.suptitle("d_c against the cost of its search (the reference's own error as its bar)",
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(prefix + ".png", dpi=130)
    print(f"wrote {prefix}.csv, {prefix}.md, {prefix}.png ({len(rows)} searches)")


if __name__ == "__main__":
    main()

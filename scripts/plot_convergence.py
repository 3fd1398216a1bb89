#!/usr/bin/env python3
"""Log-log error against run time from `granflow convergence` CSV files, one curve per knob.

Usage: plot_convergence.py OUT.png collision.csv [scene.csv]
Collision tables: restitution error and elastic energy error against wall time per collision.
Scene tables: outflow-rate error against the steps per run (the cost; wall times of a shared
machine are noisy, the step count is not), with the reference run's standard
error drawn as the statistical floor (errors below it are not resolved)."""
import csv
import sys

try:
    import matplotlib
except ImportError:
    sys.exit("plot_convergence.py needs matplotlib: bash scripts/install-deps.sh")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

out, files = sys.argv[1], sys.argv[2:]
# A seed ensemble (`--vary run.seed=...`) is not a knob: its spread of the outflow is the
# run-to-run scatter, drawn as the statistical floor in every channel panel.
seed_q = []
panels = []
for path in files:
    rows = list(csv.DictReader(open(path)))
    seeds = [r for r in rows if r["knob"] == "run.seed" and r.get("outflow_per_s")]
    seed_q += [float(r["outflow_per_s"]) for r in seeds]
    if len(seeds) < len(rows):
        panels.append((path, [r for r in rows if r["knob"] != "run.seed"]))
fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4.2), dpi=110, squeeze=False)
for ax, (path, rows) in zip(axes[0], panels):
    knobs = sorted({r["knob"] for r in rows}, key=lambda k: [r["knob"] for r in rows].index(k))
    scene = "outflow_per_s" in rows[0]
    for knob in knobs:
        rs = [r for r in rows if r["knob"] == knob]
        if scene:
            rs = [r for r in rs if r["outflow_per_s"]]  # runs the guard stopped have no value
            # Knobs that keep the step count (skin, integrator) differ in cost per step: their
            # cost axis is the wall time (noisy on shared machines; the steps are exact).
            by_wall = len({r["steps"] for r in rs}) == 1
            rs = rs[1:]  # the first is the reference (zero error by definition)
            x = [float(r["wall_s" if by_wall else "steps"]) for r in rs]
            y = [max(float(r["error_outflow"]), 1e-3) for r in rs]
        else:
            x = [float(r["relative_cost"]) for r in rs]
            y = [max(float(r["error_restitution"]), 1e-9) for r in rs]
        ax.loglog(x, y, "o-", label=knob)
        for xi, yi, r in zip(x, y, rs):
            ax.annotate(r["value"], (xi, yi), fontsize=7, textcoords="offset points", xytext=(3, 3))
    if scene:
        ref = float(rows[0]["outflow_stderr_per_s"])
        ax.axhline(ref, color="gray", ls="--", label="block standard error of the reference")
        if len(seed_q) > 1:
            m = sum(seed_q) / len(seed_q)
            sd = (sum((q - m) ** 2 for q in seed_q) / (len(seed_q) - 1)) ** 0.5
            ax.axhline(sd, color="black", ls=":",
                       label="run-to-run scatter, %d seeds (sd)" % len(seed_q))
        ax.set_ylabel("|Q - Q_ref| (grains/s)")
        ax.set_xlabel("wall time per run, s (same steps)" if by_wall
                      else "time steps per run (cost; N fixed at 800)")
        ax.set_title("channel, D = 10 mm, v0 = 0, fixed N: " + path.split("/")[-1], fontsize=8)
    else:
        for knob in ("steps_per_contact", "steps_gear5"):
            el = [r for r in rows if r["knob"] == knob]
            if el:
                ax.loglog([float(r["relative_cost"]) for r in el],
                          [float(r["error_energy_elastic"]) for r in el], "s--",
                          label="elastic energy error (%s)" % knob)
        ax.set_ylabel("|e - e_ref| (restitution)")
        ax.set_xlabel("cost per simulated second (steps, relative to paper law at 50 steps/contact)")
        ax.set_title("binary collision, paper law, vs GSL ODE: " + path.split("/")[-1], fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
fig.tight_layout()
fig.savefig(out)
print("wrote", out)

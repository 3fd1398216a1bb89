#!/usr/bin/env python3
"""Exit state against pile height, the frames and the fitted laws, for `granflow fit pile --plot`.

usage: plot_pile.py SAMPLES.csv CURVES.csv OUT.png D_m V_m_s [DIMENSION]
DIMENSION: 2 (an exit slot of the plane, n per m^2; the default) or 3 (a tube's circular orifice,
n per m^3).
SAMPLES.csv: the frames (fit pile --samples-csv); CURVES.csv: the fitted laws n(h), u(h),
sigma(h) and their effusion flux sampled over the frames' pile heights, with the laws' legends
(parameters with standard errors) as '# n:', '# u:', '# sigma:' comment lines. granflow writes
both beside the PNG; this script only draws."""
import csv
import textwrap
import sys

try:
    import matplotlib
except ImportError:
    sys.exit("plot_pile.py needs matplotlib: bash scripts/install-deps.sh")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

samples, curves_path, out = sys.argv[1:4]
D, v = float(sys.argv[4]), float(sys.argv[5])
tube = len(sys.argv) > 6 and sys.argv[6] == "3"
rows = list(csv.DictReader(open(samples)))
lines = open(curves_path).read().splitlines()
legend = {l[2:].split(":", 1)[0]: l[2:].split(":", 1)[1].strip() for l in lines if l.startswith("# ")}
curves = list(csv.DictReader([l for l in lines if not l.startswith("#")]))
h = [float(r["pile_height_m"]) * 1e3 for r in rows]
hc = [float(r["pile_height_m"]) * 1e3 for r in curves]

fig, axes = plt.subplots(1, 4, figsize=(18, 4.4), dpi=120)
# The density column is named by dimension (n_per_m3 over a tube's orifice); samples files
# before 2026-12-21 called it n_per_m2 in both.
for r in rows + curves:
    r["n"] = r["n_per_m3"] if "n_per_m3" in r else r["n_per_m2"]
panels = [("n", "number density n at the exit (m$^{-%d}$)" % (3 if tube else 2), "n"),
          ("u_m_s", "mean downward speed u (m/s)", "u"),
          ("sigma_m_s", "velocity spread $\\sigma$ (m/s)", "sigma")]
for ax, (col, label, law) in zip(axes, panels):
    ax.plot(h, [float(r[col]) for r in rows], ".", ms=2, alpha=0.4, label="frames")
    ax.plot(hc, [float(r[col]) for r in curves], "r-", label="fitted law")
    ax.set_xlabel("pile height h (mm)")
    ax.set_ylabel(label)
    # The law and its parameters above the panel, wrapped: in the legend they squeezed the axes.
    ax.set_title(textwrap.fill(legend.get(law, law), 60), fontsize=6)
    ax.legend(fontsize=6)
ax = axes[3]
ax.plot(h, [float(r["direct_flux_per_s"]) for r in rows], ".", ms=2, alpha=0.4,
        label="measured downward flux")
ax.plot(hc, [float(r["flux_per_s"]) for r in curves], "r-", label="effusion flux of the fitted laws")
ax.set_xlabel("pile height h (mm)")
ax.set_ylabel("outflow Q (grains/s)")
ax.legend(fontsize=6)
fig.suptitle("exit state against pile height, %s = %.1f mm, arrival %.2f m/s"
             % ("orifice d" if tube else "D", D * 1e3, v), fontsize=10)
fig.tight_layout()
fig.savefig(out)
print("wrote", out)

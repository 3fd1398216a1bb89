#!/usr/bin/env python3
"""Exit state against pile height from `granflow fit pile --samples-csv` with the fitted laws.

usage: plot_pile.py SAMPLES.csv OUT.png D_m V_m_s n_sat h_n a h_u c b h_r h_d s h_s sigma_floor a_p h_p
(the parameters as `granflow fit pile` prints them after "as model parameters").
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

samples, out = sys.argv[1], sys.argv[2]
D, v, n_sat, h_n, a, h_u, c, b, h_r, h_d, s, h_s, floor, a_p, h_p = (float(x) for x in sys.argv[3:18])
g = 9.8
rows = list(csv.DictReader(open(samples)))
h = [float(r["pile_height_m"]) * 1e3 for r in rows]


def law_n(x):
    return n_sat * (1 - math.exp(-x / h_n))


def law_u(x):
    return a * v * math.exp(-x / h_u) + math.sqrt(c * g * D) * (1 - b * math.exp(-x / h_r)) * math.exp(-x / h_d) \
        + a_p * math.sqrt(g * D) * (x / h_p) * math.exp(1 - x / h_p)


def law_s(x):
    return s * v * math.exp(-x / h_s) + floor


def effusion(n, u, sig):
    z = u / sig
    return n * D * (u * 0.5 * (1 + math.erf(z / math.sqrt(2))) + sig * math.exp(-z * z / 2) / math.sqrt(2 * math.pi))


hs = [max(h) * k / 200 / 1e3 for k in range(1, 201)]
fig, axes = plt.subplots(1, 4, figsize=(17, 3.8), dpi=110)
panels = [("n_per_m2", "n just above the exit (1/m^2)", law_n),
          ("u_m_s", "mean downward speed u (m/s)", law_u),
          ("sigma_m_s", "velocity spread sigma (m/s)", law_s)]
for ax, (col, label, law) in zip(axes, panels):
    ax.plot(h, [float(r[col]) for r in rows], ".", ms=2, alpha=0.4, label="frames")
    ax.plot([x * 1e3 for x in hs], [law(x) for x in hs], "r-", label="fit")
    ax.set_xlabel("pile height h (mm)")
    ax.set_ylabel(label)
    ax.legend(fontsize=7)
ax = axes[3]
ax.plot(h, [float(r["direct_flux_per_s"]) for r in rows], ".", ms=2, alpha=0.4,
        label="measured downward flux")
ax.plot([x * 1e3 for x in hs], [effusion(law_n(x), law_u(x), law_s(x)) for x in hs], "r-",
        label="effusion flux of the fitted laws")
ax.set_xlabel("pile height h (mm)")
ax.set_ylabel("outflow Q (grains/s)")
ax.legend(fontsize=7)
fig.suptitle("exit state against pile height, D = %.0f mm, arrival %.2f m/s" % (D * 1e3, v), fontsize=10)
fig.tight_layout()
fig.savefig(out)
print("wrote", out)

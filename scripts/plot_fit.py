#!/usr/bin/env python3
"""PNG of a table and its fitted curves, written by `granflow fit ... --plot OUT.png`.

Usage: plot_fit.py CURVES.csv OUT.png
CURVES.csv (granflow writes it beside the PNG as OUT.png.curves.csv): a header
`kind,name,x,y,sigma`; kind `data` rows are the table in plotted units (name = "x label|y label",
sigma may be empty), kind `fit` rows sample each fitted model over the data's range (name = its
legend: parameters with standard errors, chi^2/dof). This script only draws."""
import csv
import sys

try:
    import matplotlib
except ImportError:
    sys.exit("plot_fit.py needs matplotlib: bash scripts/install-deps.sh")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

rows = list(csv.DictReader(open(sys.argv[1])))
data = [r for r in rows if r["kind"] == "data"]
if not data:
    sys.exit(f"plot_fit.py: {sys.argv[1]} has no data rows")
fig, ax = plt.subplots(figsize=(6.0, 4.6), dpi=150)
xs = [float(r["x"]) for r in data]
ys = [float(r["y"]) for r in data]
es = [float(r["sigma"]) if r["sigma"] else 0.0 for r in data]
ax.errorbar(xs, ys, yerr=es if any(es) else None, fmt="ko", ms=4, capsize=2,
            label="data" + (" (1 standard error)" if any(es) else ""))
for name in dict.fromkeys(r["name"] for r in rows if r["kind"] == "fit"):
    pts = [r for r in rows if r["kind"] == "fit" and r["name"] == name]
    ax.plot([float(r["x"]) for r in pts], [float(r["y"]) for r in pts], "-", label=name)
x_label, _, y_label = data[0]["name"].partition("|")
ax.set_xlabel(x_label)
ax.set_ylabel(y_label)
ax.grid(True, alpha=0.3)
ax.legend(fontsize=6, loc="best")
fig.tight_layout()
fig.savefig(sys.argv[2])
print("wrote", sys.argv[2])

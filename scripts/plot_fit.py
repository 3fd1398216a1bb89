#!/usr/bin/env python3
"""PNG of a table and its fitted curves, written by `granflow fit ... --plot OUT.png`.

Usage: plot_fit.py CURVES.csv OUT.png
CURVES.csv: a header `kind,name,x,y,sigma`; kind `data` rows are the table (sigma may be empty),
kind `fit` rows sample each fitted model (name = model and parameters)."""
import csv
import sys

try:
    import matplotlib
except ImportError:
    sys.exit("plot_fit.py needs matplotlib: bash scripts/install-deps.sh")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

rows = list(csv.DictReader(open(sys.argv[1])))
fig, ax = plt.subplots(figsize=(5.5, 4.2), dpi=110)
data = [r for r in rows if r["kind"] == "data"]
xs = [float(r["x"]) for r in data]
ys = [float(r["y"]) for r in data]
es = [float(r["sigma"]) if r["sigma"] else 0.0 for r in data]
ax.errorbar(xs, ys, yerr=es, fmt="ko", ms=4, capsize=2, label="data")
for name in dict.fromkeys(r["name"] for r in rows if r["kind"] == "fit"):
    pts = [r for r in rows if r["kind"] == "fit" and r["name"] == name]
    ax.plot([float(r["x"]) for r in pts], [float(r["y"]) for r in pts], "-", label=name)
ax.set_xlabel(data[0]["name"].split("|")[0] if data else "x")
ax.set_ylabel(data[0]["name"].split("|")[1] if data and "|" in data[0]["name"] else "y")
ax.grid(True, alpha=0.3)
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(sys.argv[2])
print("wrote", sys.argv[2])

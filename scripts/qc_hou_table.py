#!/usr/bin/env python3
"""The critical inflows of `granflow critical --search inflow.rate_per_s` runs as the table of
`granflow fit hou` (columns D_m, d_m, W_m, Qc, sigma_Q) and its two speeds apart.

usage: qc_hou_table.py OUT.csv W_m=DIR [W_m=DIR ...] [--grain-diameter 0.002] [--speed V]

Each DIR is a critical search's directory (its critical.csv), made at the channel width W_m
(the search's --set channel.width_m). --speed keeps only the rows of one insertion speed.
"""
import argparse
import csv
import os
import sys


def main():
    p = argparse.ArgumentParser()
    p.add_argument("out")
    p.add_argument("dirs", nargs="+", help="W_m=DIR")
    p.add_argument("--grain-diameter", type=float, default=0.002)  # paper: R = 1 mm
    p.add_argument("--speed", default=None)
    a = p.parse_args()
    rows = []
    for spec in a.dirs:
        if "=" not in spec:
            sys.exit(f"qc_hou_table.py: '{spec}': expected W_m=DIR")
        width, d = spec.split("=", 1)
        path = os.path.join(d, "critical.csv")
        for r in csv.DictReader(open(path)):
            if not r.get("critical_rate_per_s"):
                print(f"qc_hou_table.py: {path}: no Q_c at D = {r['channel.exit_width_m']}, "
                      f"v0 = {r['inflow.speed_m_s']}: {r.get('note', '')}", file=sys.stderr)
                continue
            if a.speed is not None and float(r["inflow.speed_m_s"]) != float(a.speed):
                continue
            rows.append({"D_m": r["channel.exit_width_m"], "d_m": a.grain_diameter, "W_m": width,
                         "Qc": r["critical_rate_per_s"], "sigma_Q": r["error"],
                         "v0_m_s": r["inflow.speed_m_s"]})
    if not rows:
        sys.exit("qc_hou_table.py: no critical inflow in the directories given")
    with open(a.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {len(rows)} rows to {a.out}")


if __name__ == "__main__":
    main()

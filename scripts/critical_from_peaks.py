#!/usr/bin/env python3
"""Critical exit size from measured peak fluxes at several exits, next to the calibrated model's.

usage: critical_from_peaks.py Q_IN FIT.json...
  FIT.json: `granflow fit pile ... --inflow Q_IN --json` outputs, one per (exit, arrival speed).
  Fits whose piles did not grow past the maximum (fit pile warns) are left out.

For each arrival speed the measured maximum dilute flux Q_max(D) (largest 2.5 mm bin mean of the
outflow against pile height) is interpolated between the two exits that bracket Q_IN as a power
law, Q_max ~ D^alpha, and d_c is where it equals Q_IN. Outside the measured exits the nearest two
are extrapolated, and the line says so. The error comes from the two peaks' standard errors
(linear propagation). The same interpolation is made of the calibrated model's Q_max at each
exit (no carry-over assumed), and the model's d_c carried from each exit's calibration is listed
beside it: a model that carried to other exits correctly would give the same d_c from every exit.
"""
import json
import math
import sys
from collections import defaultdict


def crossing(d1, q1, s1, d2, q2, s2, q_in):
    alpha = math.log(q2 / q1) / math.log(d2 / d1)
    dc = d1 * (q_in / q1) ** (1 / alpha)
    # d ln dc / d ln q1 and / d ln q2, by central differences in log space.
    def at(a, b):
        al = math.log(b / a) / math.log(d2 / d1)
        return d1 * (q_in / a) ** (1 / al)
    e = 1e-6
    g1 = (at(q1 * (1 + e), q2) - at(q1 * (1 - e), q2)) / (2 * e * q1)
    g2 = (at(q1, q2 * (1 + e)) - at(q1, q2 * (1 - e))) / (2 * e * q2)
    return dc, math.hypot(g1 * s1, g2 * s2), alpha


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    q_in = float(sys.argv[1])
    runs = defaultdict(list)
    for path in sys.argv[2:]:
        with open(path) as f:
            d = json.load(f)
        if d.get("measured_peak_at_edge") or not d.get("model_max_within_samples", True):
            print("left out %s: its piles did not pass the maximum (fit pile warned)" % path)
            continue
        runs[round(d["arrival_m_s"], 3)].append(d)
    print("| arrival (m/s) | exits (mm) | measured Q_max (1/s) | alpha between exits | "
          "d_c from measured peaks (mm) | model Q_max at each exit (1/s) | d_c from model Q_max "
          "at the exits (mm) | model d_c carried from each exit (mm) |")
    print("|---" * 8 + "|")

    def interpolated(ds, qs, ss):
        if len(ds) < 2:
            return "one exit only"
        k = next((k for k in range(len(ds) - 1) if (qs[k] - q_in) * (qs[k + 1] - q_in) <= 0),
                 None)
        note = ""
        if k is None:
            k = 0 if q_in < qs[0] else len(ds) - 2
            note = " (extrapolated)"
        dc, sd, _ = crossing(ds[k], qs[k], ss[k], ds[k + 1], qs[k + 1], ss[k + 1], q_in)
        if not any(ss):  # no errors given
            return "%.2f%s" % (dc * 1e3, note)
        return "%.2f +- %.2f%s" % (dc * 1e3, sd * 1e3, note)

    for v in sorted(runs):
        rs = sorted(runs[v], key=lambda d: d["exit_width_m"])
        ds = [r["exit_width_m"] for r in rs]
        qs = [r["measured_peak_flux_per_s"] for r in rs]
        ss = [r["measured_peak_se_per_s"] for r in rs]
        qm = [r["q_max_per_s"] for r in rs]
        alphas = [math.log(qs[k + 1] / qs[k]) / math.log(ds[k + 1] / ds[k])
                  for k in range(len(rs) - 1)]
        line = "| %.2f | %s | %s | %s | %s | %s | %s | " % (
            v, ", ".join("%.0f" % (d * 1e3) for d in ds),
            ", ".join("%.0f +- %.0f" % (q, s) for q, s in zip(qs, ss)),
            ", ".join("%.2f" % a for a in alphas) or "-", interpolated(ds, qs, ss),
            ", ".join("%.0f" % q for q in qm), interpolated(ds, qm, [0.0] * len(qm)))
        line += ", ".join(
            "%.2f +- %.2f (D = %.0f)" % (r["critical_exit_m"] * 1e3, r["critical_exit_sigma_m"] * 1e3,
                                         r["exit_width_m"] * 1e3) for r in rs) + " |"
        print(line)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Coefficients of coarsegrain/erf_polynomial.hpp: erf(x) = x P(u), u = x^2 / y0 - 1,
y0 = X^2 / 2, X = 2.25, P of degree 15 interpolating erf(sqrt(y)) / sqrt(y) at the 16
Chebyshev points of y in [0, X^2], solved in 40-digit arithmetic (mpmath, Debian's
python3-mpmath), printed to 17 digits with the largest |x P(u) - erf(x)| in double arithmetic
(Horner, as the header evaluates it) on 2001 points of [0, X]. Not needed to build or test."""
import mpmath as mp

mp.mp.dps = 40
X = mp.mpf("2.25")
Y0 = X * X / 2
DEGREE = 15


def target(y):
    if y == 0:
        return 2 / mp.sqrt(mp.pi)
    s = mp.sqrt(y)
    return mp.erf(s) / s


n = DEGREE + 1
nodes = [Y0 * mp.cos(mp.pi * (k + mp.mpf(1) / 2) / n) for k in range(n)]  # u * y0
a = mp.matrix([[(z / Y0) ** p for p in range(n)] for z in nodes])
coef = mp.lu_solve(a, mp.matrix([target(Y0 + z) for z in nodes]))
c = [float(coef[p]) for p in range(n)]
worst = 0.0
for i in range(2001):
    x = float(X) * i / 2000
    u = x * x / float(Y0) - 1
    acc = c[-1]
    for p in range(n - 2, -1, -1):
        acc = acc * u + c[p]
    worst = max(worst, abs(x * acc - float(mp.erf(x))))
for v in c:
    print("%.17g," % v)
print("largest error in double arithmetic: %.3g" % worst)

// What the per-particle passes in AVX2 (planar_kick_drift.hpp in 2D, spatial_kick_drift.hpp in
// 3D) read and write: the arrays of Simulation::kick_drift_rows_impl as plain doubles.
#pragma once

#include <cstddef>

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define GRANFLOW_KICK_PASS_AVX2 1
#endif

namespace granflow {

// A pass takes grains [i0, i0 + 4 k) for the largest k that fits in [i0, i1) and returns the
// first grain not done. Per grain, as take_totals and kick_and_drift do it: f = g / (1/m) + F
// and tau = 0 + T from its entry, or with kTwo from the previous entry and then its own,
// (g / (1/m) + F') + F; the entries cleared. With kDrift: v += 2 h F/m as (v + dv) + dv,
// x = fma(v, dt, x), vp = fma(dv, extra, v), the spins alike, and the largest squared
// displacement from ref, fma(x, x, y y) (then fma(z, z, that) in 3D), into m; without:
// v = fma(h/m, F, v), w = fma(h/I, tau, w).
//
// An entry is (force, torque) of one grain: 2D (x, y, torque, padding), 32-byte aligned; 3D
// (x, y, z, torque x, y, z), 48 bytes. Vectors and spins are interleaved per grain.
struct KickDriftPass {
  // Grain i's entry at entries + (doubles per entry) (own + i); in the rows that the block
  // before reaches, a second one first at entries + (doubles per entry) (previous + i).
  double* entries;
  std::size_t own, previous;
  double g[3];  // gravity, m/s^2 (g[2] unused in 2D)
  double *f, *tau;
  const double *inv_mass, *inv_inertia;
  double *x, *v, *vp, *w, *wp;
  const double* ref;  // positions at the last list build
};

}  // namespace granflow

// The per-particle pass of a 2D step for laws with torque (Simulation::kick_drift_rows_impl),
// four grains at a time in AVX2: each grain's force and torque from its accumulator entry (or
// its two, in the rows the block before reaches), then the kicks and the drift. The same
// operations as the plain loops there (take_totals' sums, kick_and_drift), on the interleaved
// arrays as they lie: GCC's vectorisation of those loops parts x and y into vectors of their
// own and back (about 54 of its 124 instructions per four grains are shuffles); here the
// per-grain factors are spread over a grain's two components instead (bench/README.md, "The 2D
// per-particle pass in AVX2").
#pragma once

#include <cstddef>

#include "dem/kick_drift_pass.hpp"

namespace granflow {

#ifdef GRANFLOW_KICK_PASS_AVX2
// Grains [i0, i0 + 4 k) as KickDriftPass states; returns the first grain not done.
template <bool kDrift, bool kTwo = false>
std::size_t planar_sum_kick_drift(const KickDriftPass& p, std::size_t i0, std::size_t i1, double h,
                                  double dt, double extra, double& m) {
  const __m256d g = _mm256_set_pd(p.g[1], p.g[0], p.g[1], p.g[0]), zero = _mm256_setzero_pd(),
                hv = _mm256_set1_pd(h), dtv = _mm256_set1_pd(dt), ex = _mm256_set1_pd(extra);
  // A max over even lanes only: the odd ones hold y^2 + x^2 fused the other way round.
  __m256d mm = _mm256_set1_pd(m);
  std::size_t i = i0;
  for (; i + 4 <= i1; i += 4) {
    const __m256d im = _mm256_loadu_pd(p.inv_mass + i);
    // A grain's factor over its two components: (k0, k0, k1, k1) and (k2, k2, k3, k3).
    const auto low = [](__m256d a) { return _mm256_permute4x64_pd(a, 0x50); };
    const auto high = [](__m256d a) { return _mm256_permute4x64_pd(a, 0xfa); };
    // f = g / (1/m) + F, tau = 0 + T per entry, the entries cleared (take_totals' operations).
    __m256d f01 = _mm256_div_pd(g, low(im)), f23 = _mm256_div_pd(g, high(im)), tau = zero;
    const auto add_entries = [&](std::size_t first) {
      double* const e = p.entries + 4 * (first + i);
      const __m256d e0 = _mm256_load_pd(e), e1 = _mm256_load_pd(e + 4), e2 = _mm256_load_pd(e + 8),
                    e3 = _mm256_load_pd(e + 12);
      f01 = _mm256_add_pd(f01, _mm256_permute2f128_pd(e0, e1, 0x20));
      f23 = _mm256_add_pd(f23, _mm256_permute2f128_pd(e2, e3, 0x20));
      const __m256d t0213 = _mm256_unpacklo_pd(_mm256_permute2f128_pd(e0, e1, 0x31),
                                               _mm256_permute2f128_pd(e2, e3, 0x31));
      tau = _mm256_add_pd(tau, _mm256_permute4x64_pd(t0213, 0xd8));
      for (int k = 0; k < 16; k += 4) _mm256_store_pd(e + k, zero);
    };
    if constexpr (kTwo) add_entries(p.previous);
    add_entries(p.own);
    _mm256_storeu_pd(p.f + 2 * i, f01);
    _mm256_storeu_pd(p.f + 2 * i + 4, f23);
    _mm256_storeu_pd(p.tau + i, tau);
    const __m256d kv = _mm256_mul_pd(hv, im),
                  kw = _mm256_mul_pd(hv, _mm256_loadu_pd(p.inv_inertia + i));
    const __m256d kv01 = low(kv), kv23 = high(kv);
    double* const xv = p.x + 2 * i;
    double* const vv = p.v + 2 * i;
    if constexpr (kDrift) {
      const auto half = [&](std::size_t at, __m256d k, __m256d f) {
        const __m256d dv = _mm256_mul_pd(k, f);
        const __m256d vi = _mm256_add_pd(_mm256_add_pd(_mm256_loadu_pd(vv + at), dv), dv);
        const __m256d xi = _mm256_fmadd_pd(vi, dtv, _mm256_loadu_pd(xv + at));
        _mm256_storeu_pd(vv + at, vi);
        _mm256_storeu_pd(xv + at, xi);
        _mm256_storeu_pd(p.vp + 2 * i + at, _mm256_fmadd_pd(dv, ex, vi));
        const __m256d d = _mm256_sub_pd(xi, _mm256_loadu_pd(p.ref + 2 * i + at));
        const __m256d sq = _mm256_mul_pd(d, d);
        // Even lanes: x^2 + y^2 as the plain loop forms it, fma(x, x, y^2).
        const __m256d d2 = _mm256_fmadd_pd(d, d, _mm256_permute_pd(sq, 0x5));
        mm = _mm256_max_pd(d2, mm);
      };
      half(0, kv01, f01);
      half(4, kv23, f23);
      const __m256d dw = _mm256_mul_pd(kw, tau);
      const __m256d wi = _mm256_add_pd(_mm256_add_pd(dw, _mm256_loadu_pd(p.w + i)), dw);
      _mm256_storeu_pd(p.w + i, wi);
      _mm256_storeu_pd(p.wp + i, _mm256_fmadd_pd(dw, ex, wi));
    } else {
      _mm256_storeu_pd(vv, _mm256_fmadd_pd(kv01, f01, _mm256_loadu_pd(vv)));
      _mm256_storeu_pd(vv + 4, _mm256_fmadd_pd(kv23, f23, _mm256_loadu_pd(vv + 4)));
      _mm256_storeu_pd(p.w + i, _mm256_fmadd_pd(kw, tau, _mm256_loadu_pd(p.w + i)));
    }
  }
  if constexpr (kDrift) {
    alignas(32) double lanes[4];
    _mm256_store_pd(lanes, mm);
    for (const double d2 : {lanes[0], lanes[2]}) m = m < d2 ? d2 : m;
  }
  return i;
}
#endif

}  // namespace granflow

// The per-particle pass of a 3D step for laws with torque (Simulation::kick_drift_rows_impl),
// four grains at a time in AVX2: the 3D counterpart of planar_kick_drift.hpp. Four grains'
// (x, y, z) triples lie in three vectors as they are stored, (x0 y0 z0 x1) (y1 z1 x2 y2)
// (z2 x3 y3 z3); a grain's factor (1/m, h/m, h/I) is spread over its three components by one
// `vpermpd` per vector, and the 48-byte entries (force, torque) are read by loads that take
// those vectors' lanes directly (blends of a broadcast, two-half loads), so that only the
// largest displacement needs its components parted into x, y and z (bench/README.md, "The 3D
// per-particle pass in AVX2").
#pragma once

#include <cstddef>

#include "dem/kick_drift_pass.hpp"

namespace granflow {

#ifdef GRANFLOW_KICK_PASS_AVX2
// Grains [i0, i0 + 4 k) as KickDriftPass states; returns the first grain not done.
template <bool kDrift, bool kTwo = false>
std::size_t spatial_sum_kick_drift(const KickDriftPass& p, std::size_t i0, std::size_t i1, double h,
                                   double dt, double extra, double& m) {
  // The three component patterns of four grains' triples, and a grain's factor spread over them.
  const __m256d g_a = _mm256_setr_pd(p.g[0], p.g[1], p.g[2], p.g[0]),
                g_b = _mm256_setr_pd(p.g[1], p.g[2], p.g[0], p.g[1]),
                g_c = _mm256_setr_pd(p.g[2], p.g[0], p.g[1], p.g[2]);
  const auto spread_a = [](__m256d k) { return _mm256_permute4x64_pd(k, 0x40); };  // k0 k0 k0 k1
  const auto spread_b = [](__m256d k) { return _mm256_permute4x64_pd(k, 0xa5); };  // k1 k1 k2 k2
  const auto spread_c = [](__m256d k) { return _mm256_permute4x64_pd(k, 0xfe); };  // k2 k3 k3 k3
  const __m256d zero = _mm256_setzero_pd(), hv = _mm256_set1_pd(h), dtv = _mm256_set1_pd(dt),
                ex = _mm256_set1_pd(extra);
  __m256d mm = _mm256_set1_pd(m);
  std::size_t i = i0;
  for (; i + 4 <= i1; i += 4) {
    const __m256d im = _mm256_loadu_pd(p.inv_mass + i);
    __m256d fs[3] = {_mm256_div_pd(g_a, spread_a(im)), _mm256_div_pd(g_b, spread_b(im)),
                     _mm256_div_pd(g_c, spread_c(im))},
            ts[3] = {zero, zero, zero};
    // Entries k = 0..3 at e + 6 k: the forces are doubles 0-2, 6-8, 12-14, 18-20, the torques
    // 3-5, 9-11, 15-17, 21-23.
    const auto add_entries = [&](std::size_t first) {
      double* const e = p.entries + 6 * (first + i);
      fs[0] = _mm256_add_pd(fs[0],
                            _mm256_blend_pd(_mm256_loadu_pd(e), _mm256_broadcast_sd(e + 6), 0x8));
      fs[1] = _mm256_add_pd(fs[1], _mm256_loadu2_m128d(e + 12, e + 7));
      fs[2] = _mm256_add_pd(
          fs[2], _mm256_blend_pd(_mm256_loadu_pd(e + 17), _mm256_broadcast_sd(e + 14), 0x1));
      ts[0] = _mm256_add_pd(
          ts[0], _mm256_blend_pd(_mm256_loadu_pd(e + 3), _mm256_broadcast_sd(e + 9), 0x8));
      ts[1] = _mm256_add_pd(ts[1], _mm256_loadu2_m128d(e + 15, e + 10));
      ts[2] = _mm256_add_pd(
          ts[2], _mm256_blend_pd(_mm256_loadu_pd(e + 20), _mm256_broadcast_sd(e + 17), 0x1));
      for (int k = 0; k < 24; k += 4) _mm256_storeu_pd(e + k, zero);
    };
    if constexpr (kTwo) add_entries(p.previous);
    add_entries(p.own);
    const __m256d kv = _mm256_mul_pd(hv, im),
                  kw = _mm256_mul_pd(hv, _mm256_loadu_pd(p.inv_inertia + i));
    const __m256d kvs[3] = {spread_a(kv), spread_b(kv), spread_c(kv)},
                  kws[3] = {spread_a(kw), spread_b(kw), spread_c(kw)};
    const std::size_t at = 3 * i;
    __m256d d[3];
    for (int k = 0; k < 3; ++k) {
      const std::size_t c = at + 4 * k;
      _mm256_storeu_pd(p.f + c, fs[k]);
      _mm256_storeu_pd(p.tau + c, ts[k]);
      if constexpr (kDrift) {
        const __m256d dv = _mm256_mul_pd(kvs[k], fs[k]);
        const __m256d vi = _mm256_add_pd(_mm256_add_pd(_mm256_loadu_pd(p.v + c), dv), dv);
        const __m256d xi = _mm256_fmadd_pd(vi, dtv, _mm256_loadu_pd(p.x + c));
        _mm256_storeu_pd(p.v + c, vi);
        _mm256_storeu_pd(p.x + c, xi);
        _mm256_storeu_pd(p.vp + c, _mm256_fmadd_pd(dv, ex, vi));
        d[k] = _mm256_sub_pd(xi, _mm256_loadu_pd(p.ref + c));
        const __m256d dw = _mm256_mul_pd(kws[k], ts[k]);
        const __m256d wi = _mm256_add_pd(_mm256_add_pd(_mm256_loadu_pd(p.w + c), dw), dw);
        _mm256_storeu_pd(p.w + c, wi);
        _mm256_storeu_pd(p.wp + c, _mm256_fmadd_pd(dw, ex, wi));
      } else {
        _mm256_storeu_pd(p.v + c, _mm256_fmadd_pd(kvs[k], fs[k], _mm256_loadu_pd(p.v + c)));
        _mm256_storeu_pd(p.w + c, _mm256_fmadd_pd(kws[k], ts[k], _mm256_loadu_pd(p.w + c)));
      }
    }
    if constexpr (kDrift) {
      // The displacements parted into the grains' x, y and z: from (x0 y0 z0 x1) (y1 z1 x2 y2)
      // (z2 x3 y3 z3) by two lane swaps, three in-lane permutes and five blends.
      const __m256d u = _mm256_permute2f128_pd(d[0], d[2], 0x30);  // x0 y0 y3 z3
      const __m256d s = _mm256_permute2f128_pd(d[0], d[2], 0x21);  // z0 x1 z2 x3
      const __m256d dx = _mm256_blend_pd(_mm256_shuffle_pd(u, s, 0xa), d[1], 0x4);
      const __m256d dy =
          _mm256_blend_pd(_mm256_permute_pd(u, 0x1), _mm256_permute_pd(d[1], 0x4), 0x6);
      const __m256d dz = _mm256_blend_pd(_mm256_blend_pd(s, d[1], 0x2), u, 0x8);
      const __m256d d2 = _mm256_fmadd_pd(dz, dz, _mm256_fmadd_pd(dx, dx, _mm256_mul_pd(dy, dy)));
      mm = _mm256_max_pd(d2, mm);
    }
  }
  if constexpr (kDrift) {
    alignas(32) double lanes[4];
    _mm256_store_pd(lanes, mm);
    for (const double d2 : lanes) m = m < d2 ? d2 : m;
  }
  return i;
}
#endif

}  // namespace granflow

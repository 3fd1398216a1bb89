// erf(x) by piecewise cubic Hermite interpolation of std::erf on a uniform grid, for the contact
// stress's line integrals (SegmentIntegral, kernels.hpp), whose arguments stay within
// |x| <= c / (sqrt(2) w) = 3 / sqrt(2) for the Gaussian cut at c = 3 w. Interpolating erf and
// erf' = 2/sqrt(pi) exp(-x^2) at the nodes, spacing h = 1/256, errs by at most
// h^4 / 384 max|erf^(4)| = h^4 / 384 x 4.3 (Burden & Faires, Numerical Analysis, Thm. 3.9),
// 2.7e-12 here (tests/test_coarsegrain.cpp measures it against std::erf). It replaces glibc's
// erf (branches on the argument's range, no vector form) with four loads and three
// multiply-adds, which a loop can vectorise. Beyond the table it returns std::erf.
//
// An interval's four coefficients sit together in one 32-byte block: with AVX2, `inside4` loads
// four arguments' blocks whole and transposes them (the contact stress's loop, fields.cpp), where
// a table per coefficient needs sixteen single loads; the hardware gather is slower still here
// (bench/README.md, "Contact stress").
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define GRANFLOW_ERF_TABLE_AVX2 1
#endif

namespace granflow::cg {

class ErfTable {
 public:
  static constexpr double kStep = 1.0 / 256, kLast = 2.25;  // 3 / sqrt(2) = 2.1213, with margin
  static constexpr int kIntervals = static_cast<int>(kLast / kStep);

  ErfTable() {
    const double slope = 2 / std::sqrt(M_PI);
    for (int i = 0; i < kIntervals; ++i) {
      const double x0 = i * kStep, x1 = x0 + kStep;
      const double f0 = std::erf(x0), f1 = std::erf(x1);
      const double d0 = slope * std::exp(-x0 * x0) * kStep, d1 = slope * std::exp(-x1 * x1) * kStep;
      // The Hermite cubic in u = (x - x0) / h: f0 + d0 u + (3 df - 2 d0 - d1) u^2
      // + (d0 + d1 - 2 df) u^3, df = f1 - f0.
      const double df = f1 - f0;
      double* const c = &c_[4 * static_cast<std::size_t>(i)];
      c[0] = f0;
      c[1] = d0;
      c[2] = 3 * df - 2 * d0 - d1;
      c[3] = d0 + d1 - 2 * df;
    }
  }

  double operator()(double x) const { return std::abs(x) < kLast ? inside(x) : std::erf(x); }

  // |x| < kLast (unchecked).
  double inside(double x) const {
    const double a = std::abs(x);
    const double scaled = a * (1 / kStep);
    const int i = static_cast<int>(scaled);
    const double u = scaled - i;
    const double* const c = &c_[4 * static_cast<std::size_t>(i)];
    return std::copysign(c[0] + u * (c[1] + u * (c[2] + u * c[3])), x);
  }

#ifdef GRANFLOW_ERF_TABLE_AVX2
  // `inside` for four arguments, |x| < kLast (unchecked); the same cubic, by fused multiply-adds
  // (so it may differ from `inside` in the last bit).
  __m256d inside4(__m256d x) const {
    const __m256d sign = _mm256_set1_pd(-0.0);
    const __m256d scaled = _mm256_mul_pd(_mm256_andnot_pd(sign, x), _mm256_set1_pd(1 / kStep));
    const __m128i i = _mm256_cvttpd_epi32(scaled);
    const __m256d u = _mm256_sub_pd(scaled, _mm256_cvtepi32_pd(i));
    const auto block = [&](int k) { return _mm256_load_pd(&c_[4 * static_cast<std::size_t>(k)]); };
    const __m256d r0 = block(_mm_extract_epi32(i, 0)), r1 = block(_mm_extract_epi32(i, 1)),
                  r2 = block(_mm_extract_epi32(i, 2)), r3 = block(_mm_extract_epi32(i, 3));
    // Transpose: c_k holds coefficient k of the four arguments.
    const __m256d lo01 = _mm256_unpacklo_pd(r0, r1), hi01 = _mm256_unpackhi_pd(r0, r1),
                  lo23 = _mm256_unpacklo_pd(r2, r3), hi23 = _mm256_unpackhi_pd(r2, r3);
    const __m256d c0 = _mm256_permute2f128_pd(lo01, lo23, 0x20),
                  c1 = _mm256_permute2f128_pd(hi01, hi23, 0x20),
                  c2 = _mm256_permute2f128_pd(lo01, lo23, 0x31),
                  c3 = _mm256_permute2f128_pd(hi01, hi23, 0x31);
    const __m256d v = _mm256_fmadd_pd(u, _mm256_fmadd_pd(u, _mm256_fmadd_pd(u, c3, c2), c1), c0);
    return _mm256_or_pd(v, _mm256_and_pd(sign, x));
  }
#endif

  static const ErfTable& instance() {
    static const ErfTable table;
    return table;
  }

 private:
  // Interval i's cubic: c_[4i] + u (c_[4i+1] + u (c_[4i+2] + u c_[4i+3])), a 32-byte block.
  alignas(32) std::array<double, 4 * kIntervals> c_{};
};

}  // namespace granflow::cg

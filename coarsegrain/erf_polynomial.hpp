// erf(x) for |x| <= kLast as x P(x^2), P a polynomial of degree 15, for the contact stress's
// line integrals (SegmentIntegral, kernels.hpp; the 2D Gaussian's boxes, planar_contact.cpp),
// whose arguments stay within |x| <= c / (sqrt(2) w) = 3 / sqrt(2) = 2.1213 for the Gaussian
// cut at c = 3 w. P interpolates erf(sqrt(y)) / sqrt(y) at the 16 Chebyshev points of y in
// [0, kLast^2] (scripts/fit_erf_polynomial.py prints the coefficients and the error); in
// double arithmetic it errs by at most 2.8e-14 on [-kLast, kLast] (tests/test_coarsegrain.cpp
// measures it against std::erf). Odd by construction, so no sign handling; sixteen
// multiply-adds and no loads: four arguments take the same instructions as one
// (bench/README.md, "Contact stress: erf as a polynomial"). It replaces a cubic Hermite table
// (2.7e-12; its four coefficients per argument had to be loaded and transposed).
#pragma once

#include <array>
#include <cmath>
#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define GRANFLOW_ERF_AVX2 1
#endif

namespace granflow::cg::erf_polynomial {

inline constexpr double kLast = 2.25;                  // the fitted range, 3 / sqrt(2) with margin
inline constexpr double kInvY0 = 2 / (kLast * kLast);  // u = x^2 / y0 - 1 spans [-1, 1]
// P's coefficients in u, lowest first (scripts/fit_erf_polynomial.py).
inline constexpr std::array<double, 16> kCoefficients = {
    0.6131722365910296,     -0.261699472204519,      0.13946494269627957,
    -0.068287633723006988,  0.029418981810534817,    -0.011121155468654198,
    0.0037161106164410635,  -0.0011080807849518555,  0.00029761340199479608,
    -7.261466096133477e-05, 1.6218753416715215e-05,  -3.3368678402249652e-06,
    6.3319623361577392e-07, -1.1256641577447094e-07, 2.0573660297257541e-08,
    -3.1795563138398878e-09};

// |x| <= kLast (unchecked: beyond it the polynomial leaves erf quickly).
inline double inside(double x) {
  const double u = x * x * kInvY0 - 1;
  double p = kCoefficients[15];
  for (int k = 14; k >= 0; --k) p = p * u + kCoefficients[static_cast<std::size_t>(k)];
  return x * p;
}

// erf anywhere: the polynomial inside its range, the library's beyond.
inline double anywhere(double x) {
  return std::abs(x) <= kLast ? inside(x) : std::erf(x);
}

#ifdef GRANFLOW_ERF_AVX2
// erf(x2) - erf(x1) for four pairs of arguments within the range: the two polynomials'
// multiply-adds interleaved, so their chains overlap.
inline __m256d difference4(__m256d x2, __m256d x1) {
  const __m256d scale = _mm256_set1_pd(kInvY0), one = _mm256_set1_pd(1.0);
  const __m256d u1 = _mm256_fmsub_pd(_mm256_mul_pd(x1, x1), scale, one),
                u2 = _mm256_fmsub_pd(_mm256_mul_pd(x2, x2), scale, one);
  __m256d p1 = _mm256_set1_pd(kCoefficients[15]), p2 = p1;
  for (int k = 14; k >= 0; --k) {
    const __m256d c = _mm256_set1_pd(kCoefficients[static_cast<std::size_t>(k)]);
    p1 = _mm256_fmadd_pd(p1, u1, c);
    p2 = _mm256_fmadd_pd(p2, u2, c);
  }
  return _mm256_fmsub_pd(x2, p2, _mm256_mul_pd(x1, p1));
}

// The same for eight pairs, in functions compiled for AVX-512 (planar_contact.cpp).
[[gnu::target("avx512f")]] inline __m512d difference8(__m512d x2, __m512d x1) {
  const __m512d scale = _mm512_set1_pd(kInvY0), one = _mm512_set1_pd(1.0);
  const __m512d u1 = _mm512_fmsub_pd(_mm512_mul_pd(x1, x1), scale, one),
                u2 = _mm512_fmsub_pd(_mm512_mul_pd(x2, x2), scale, one);
  __m512d p1 = _mm512_set1_pd(kCoefficients[15]), p2 = p1;
  for (int k = 14; k >= 0; --k) {
    const __m512d c = _mm512_set1_pd(kCoefficients[static_cast<std::size_t>(k)]);
    p1 = _mm512_fmadd_pd(p1, u1, c);
    p2 = _mm512_fmadd_pd(p2, u2, c);
  }
  return _mm512_fmsub_pd(x2, p2, _mm512_mul_pd(x1, p1));
}

// Two such differences, da = erf(x2a) - erf(x1a) and db, their four chains interleaved.
[[gnu::target("avx512f")]] inline void difference8x2(__m512d x2a, __m512d x1a, __m512d x2b,
                                                     __m512d x1b, __m512d& da, __m512d& db) {
  const __m512d scale = _mm512_set1_pd(kInvY0), one = _mm512_set1_pd(1.0);
  const __m512d u1a = _mm512_fmsub_pd(_mm512_mul_pd(x1a, x1a), scale, one),
                u2a = _mm512_fmsub_pd(_mm512_mul_pd(x2a, x2a), scale, one),
                u1b = _mm512_fmsub_pd(_mm512_mul_pd(x1b, x1b), scale, one),
                u2b = _mm512_fmsub_pd(_mm512_mul_pd(x2b, x2b), scale, one);
  __m512d p1a = _mm512_set1_pd(kCoefficients[15]), p2a = p1a, p1b = p1a, p2b = p1a;
  for (int k = 14; k >= 0; --k) {
    const __m512d c = _mm512_set1_pd(kCoefficients[static_cast<std::size_t>(k)]);
    p1a = _mm512_fmadd_pd(p1a, u1a, c);
    p2a = _mm512_fmadd_pd(p2a, u2a, c);
    p1b = _mm512_fmadd_pd(p1b, u1b, c);
    p2b = _mm512_fmadd_pd(p2b, u2b, c);
  }
  da = _mm512_fmsub_pd(x2a, p2a, _mm512_mul_pd(x1a, p1a));
  db = _mm512_fmsub_pd(x2b, p2b, _mm512_mul_pd(x1b, p1b));
}
#endif

}  // namespace granflow::cg::erf_polynomial

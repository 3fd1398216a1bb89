// erf(x) for |x| <= kLast as x P(x^2), P a polynomial of degree 15, for the contact stress's
// line integrals (SegmentIntegral, kernels.hpp; the 2D Gaussian's boxes, fields.cpp), whose
// arguments stay within |x| <= c / (sqrt(2) w) = 3 / sqrt(2) = 2.1213 for the Gaussian cut at
// c = 3 w. P interpolates erf(sqrt(y)) / sqrt(y) at the 16 Chebyshev points of y in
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
#endif

}  // namespace granflow::cg::erf_polynomial

// erf(x) by piecewise cubic Hermite interpolation of std::erf on a uniform grid, for the contact
// stress's line integrals (SegmentIntegral, kernels.hpp), whose arguments stay within
// |x| <= c / (sqrt(2) w) = 3 / sqrt(2) for the Gaussian cut at c = 3 w. Interpolating erf and
// erf' = 2/sqrt(pi) exp(-x^2) at the nodes, spacing h = 1/256, errs by at most
// h^4 / 384 max|erf^(4)| = h^4 / 384 x 4.3 (Burden & Faires, Numerical Analysis, Thm. 3.9),
// 2.7e-12 here (tests/test_coarsegrain.cpp measures it against std::erf). It replaces glibc's
// erf (branches on the argument's range, no vector form) with four loads and three
// multiply-adds, which a loop can vectorise. Beyond the table it returns std::erf.
#pragma once

#include <array>
#include <cmath>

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
      c0_[i] = f0;
      c1_[i] = d0;
      c2_[i] = 3 * df - 2 * d0 - d1;
      c3_[i] = d0 + d1 - 2 * df;
    }
  }

  double operator()(double x) const { return std::abs(x) < kLast ? inside(x) : std::erf(x); }

  // |x| < kLast (unchecked).
  double inside(double x) const {
    const double a = std::abs(x);
    const double scaled = a * (1 / kStep);
    const int i = static_cast<int>(scaled);
    const double u = scaled - i;
    const double value = c0_[i] + u * (c1_[i] + u * (c2_[i] + u * c3_[i]));
    return std::copysign(value, x);
  }

  static const ErfTable& instance() {
    static const ErfTable table;
    return table;
  }

 private:
  // Each coefficient in an array of its own, so a vectorised loop gathers them.
  std::array<double, kIntervals> c0_{}, c1_{}, c2_{}, c3_{};
};

}  // namespace granflow::cg

// Coarse-graining kernels phi(r), normalised so that their integral over the plane (2D) or space
// (3D) is one (physics.md 5).
//   gaussian:  width w = standard deviation per coordinate, cut off at c = 3 w (MercuryDPM's
//              default) and renormalised for the cut;
//   lucy:      phi = N (1 + 3 r/c)(1 - r/c)^3, width = cutoff c (MercuryDPM convention);
//              N = 5/(pi c^2) in 2D, 105/(16 pi c^3) in 3D;
//   bin:       uniform disc/ball of radius c = width (Heaviside).
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "coarsegrain/erf_polynomial.hpp"

namespace granflow::cg {

enum class KernelKind { Gaussian, Lucy, Bin };

struct Kernel {
  KernelKind kind = KernelKind::Gaussian;
  double width_m = 1e-3;
  int dim = 2;
  double cutoff_m = 0, norm = 0, inv_2w2 = 0, inv_c = 0;

  static Kernel make(const std::string& name, double width_m, int dim) {
    Kernel k;
    if (!(width_m > 0) || !std::isfinite(width_m))
      throw std::invalid_argument("kernel width " + std::to_string(width_m) + " m must be > 0");
    if (dim != 2 && dim != 3) throw std::invalid_argument("kernel dimension must be 2 or 3");
    k.width_m = width_m;
    k.dim = dim;
    if (name == "gaussian") {
      k.kind = KernelKind::Gaussian;
      k.cutoff_m = 3 * width_m;
      const double w2 = width_m * width_m;
      k.inv_2w2 = 1.0 / (2 * w2);
      const double z = k.cutoff_m / width_m;
      // Probability mass of a D-dimensional Gaussian inside radius c.
      const double inside = dim == 2 ? 1 - std::exp(-0.5 * z * z)
                                     : std::erf(z / std::sqrt(2.0)) -
                                           std::sqrt(2 / M_PI) * z * std::exp(-0.5 * z * z);
      k.norm = 1.0 / (std::pow(2 * M_PI * w2, 0.5 * dim) * inside);
    } else if (name == "lucy") {
      k.kind = KernelKind::Lucy;
      k.cutoff_m = width_m;
      k.norm = dim == 2 ? 5 / (M_PI * width_m * width_m) : 105 / (16 * M_PI * std::pow(width_m, 3));
    } else if (name == "bin") {
      k.kind = KernelKind::Bin;
      k.cutoff_m = width_m;
      k.norm = dim == 2 ? 1 / (M_PI * width_m * width_m) : 3 / (4 * M_PI * std::pow(width_m, 3));
    } else {
      throw std::invalid_argument("unknown kernel '" + name + "'; allowed: gaussian|lucy|bin");
    }
    k.inv_c = 1.0 / k.cutoff_m;
    return k;
  }

  const char* name() const {
    return kind == KernelKind::Gaussian ? "gaussian" : kind == KernelKind::Lucy ? "lucy" : "bin";
  }

  // psi = integral over s in [0, 1] of phi(p - (c - s b)): the kernel along the segment from c to
  // c - b (a contact's branch vector), for the contact stress. SegmentIntegral below, for one
  // point.
  double line_integral(const double* p, const double* c, const double* b) const;

  // phi at squared distance r2 [m^2]; zero beyond the cutoff.
  double operator()(double r2) const {
    if (r2 >= cutoff_m * cutoff_m) return 0.0;
    switch (kind) {
      case KernelKind::Gaussian:
        return norm * std::exp(-r2 * inv_2w2);
      case KernelKind::Lucy: {
        const double q = std::sqrt(r2) * inv_c, u = 1 - q;
        return norm * (1 + 3 * q) * u * u * u;
      }
      case KernelKind::Bin:
        return norm;
    }
    return 0.0;
  }
};

// The kernel along one segment (a contact's branch) at many points p: what depends on the
// segment alone is computed once. Exact for the Gaussian (erf, over the part of the segment
// inside the cutoff; erf from erf_polynomial.hpp, within 2.8e-14, whose range the arguments inside
// the cutoff never leave: |x| <= c / (sqrt(2) w)) and the bin kernel (the length inside); the
// Lucy kernel by 16-point Gauss-Legendre over the part inside, where it is smooth.
class SegmentIntegral {
 public:
  SegmentIntegral(const Kernel& k, const double* c, const double* b) : k_(k), c_(c), b_(b) {
    for (int a = 0; a < k.dim; ++a) l2_ += b[a] * b[a];
    if (l2_ > 0) {
      inv_l2_ = 1 / l2_;
      const double l = std::sqrt(l2_);
      inv_l_ = 1 / l;
      kk_ = l / (std::sqrt(2.0) * k.width_m);
      prefactor_ = k.norm * std::sqrt(M_PI) / (2 * kk_);
    }
    c2_ = k.cutoff_m * k.cutoff_m;
  }

  double operator()(const double* p) const {
    double d0b = 0, d02 = 0;
    for (int a = 0; a < k_.dim; ++a) {
      const double d = p[a] - c_[a];
      d0b += d * b_[a];
      d02 += d * d;
    }
    if (l2_ == 0.0) return k_(d02);
    const double t2 = std::max(0.0, d02 - d0b * d0b * inv_l2_);  // squared distance to the line
    if (t2 >= c2_) return 0.0;
    const double s_star = -d0b * inv_l2_, half = std::sqrt(c2_ - t2) * inv_l_;
    const double s1 = std::max(0.0, s_star - half), s2 = std::min(1.0, s_star + half);
    if (s2 <= s1) return 0.0;
    switch (k_.kind) {
      case KernelKind::Gaussian:
        return prefactor_ * std::exp(-t2 * k_.inv_2w2) *
               (erf_polynomial::inside(kk_ * (s2 - s_star)) -
                erf_polynomial::inside(kk_ * (s1 - s_star)));
      case KernelKind::Bin:
        return k_.norm * (s2 - s1);
      case KernelKind::Lucy: {
        static const double x[8] = {0.0950125098376374, 0.2816035507792589, 0.4580167776572274,
                                    0.6178762444026438, 0.7554044083550030, 0.8656312023878318,
                                    0.9445750230732326, 0.9894009349916499};
        static const double w[8] = {0.1894506104550685, 0.1826034150449236, 0.1691565193950025,
                                    0.1495959888165767, 0.1246289712555339, 0.0951585116824928,
                                    0.0622535239386479, 0.0271524594117541};
        const double mid = 0.5 * (s1 + s2), hw = 0.5 * (s2 - s1);
        double sum = 0;
        for (int i = 0; i < 8; ++i)
          for (int sign : {-1, 1}) {
            const double s = mid + sign * hw * x[i], u = s - s_star;
            sum += w[i] * k_(t2 + l2_ * u * u);
          }
        return hw * sum;
      }
    }
    return 0.0;
  }

 private:
  const Kernel& k_;
  const double *c_, *b_;
  double l2_ = 0, inv_l2_ = 0, inv_l_ = 0, kk_ = 0, prefactor_ = 0, c2_ = 0;
};

inline double Kernel::line_integral(const double* p, const double* c, const double* b) const {
  return SegmentIntegral(*this, c, b)(p);
}

}  // namespace granflow::cg

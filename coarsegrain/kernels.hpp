// Coarse-graining kernels phi(r), normalised so that their integral over the plane (2D) or space
// (3D) is one (physics.md 5).
//   gaussian:  width w = standard deviation per coordinate, cut off at c = 3 w (MercuryDPM's
//              default) and renormalised for the cut;
//   lucy:      phi = N (1 + 3 r/c)(1 - r/c)^3, width = cutoff c (MercuryDPM convention);
//              N = 5/(pi c^2) in 2D, 105/(16 pi c^3) in 3D;
//   bin:       uniform disc/ball of radius c = width (Heaviside).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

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

}  // namespace granflow::cg

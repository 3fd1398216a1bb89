// Contact laws as small value types (ARCHITECTURE.md, "how to add a contact law").
//
// A normal law maps overlap xi [m] and overlap rate xi_dot [m/s] (positive while approaching) to a
// non-negative force magnitude [N]. The clamp at zero is physical: a viscoelastic contact ends when
// the force reaches zero, not when xi = 0 (Schwager & Poeschel, PRE 78, 051304 (2008)).
// Each law also answers the questions the stability guard asks: the elastic energy stored at xi,
// the contact duration of a binary collision, and the stiffness dF/dxi at xi.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

namespace granflow {

// 2 * int_0^1 (1 - x^{5/2})^{-1/2} dx = (4/5) Gamma(2/5) Gamma(1/2) / Gamma(9/10): the Hertz
// contact-time constant in t_c = kHertzTimeConstant * xi_max / v (physics.md 1.4).
inline constexpr double kHertzTimeConstant = 2.943275;

// Kuwabara-Kono / Brilliantov viscoelastic Hertz law, reading A of physics.md 1.2:
// F = max(0, k_n xi^{3/2} + kappa_n xi^{1/2} xi_dot), no sqrt(R_eff) prefactor.
struct KuwabaraKonoNormal {
  double k_n;      // N m^-3/2
  double kappa_n;  // N s m^-3/2
  static constexpr const char* name = "kuwabara_kono";

  double force(double xi, double xi_dot) const {
    const double s = std::sqrt(xi);
    return std::max(0.0, s * (k_n * xi + kappa_n * xi_dot));
  }
  // Before the clamp: its sign change ends a viscoelastic contact.
  double unclamped_force(double xi, double xi_dot) const {
    return std::sqrt(xi) * (k_n * xi + kappa_n * xi_dot);
  }
  double elastic_force(double xi) const { return k_n * xi * std::sqrt(xi); }
  double elastic_energy(double xi) const { return 0.4 * k_n * xi * xi * std::sqrt(xi); }
  double stiffness(double xi) const { return 1.5 * k_n * std::sqrt(xi); }
  double damping(double xi) const { return kappa_n * std::sqrt(xi); }  // dF/d(xi_dot), N s/m
  // Largest overlap of an undamped collision at normal speed v (physics.md 1.4).
  double max_overlap(double m_eff, double v) const {
    return std::pow(1.25 * m_eff * v * v / k_n, 0.4);
  }
  // Undamped Hertz duration 3.218 (m_eff/k)^{2/5} v^{-1/5}. The damped collision is about 1%
  // shorter for the paper's numbers (physics.md 1.6); the guard's safety factor covers that.
  double contact_time(double m_eff, double v) const {
    return kHertzTimeConstant * max_overlap(m_eff, v) / v;
  }
};

// Elastic Hertz: F = k_n xi^{3/2}.
struct HertzNormal {
  double k_n;  // N m^-3/2
  static constexpr const char* name = "hertz";

  double force(double xi, double /*xi_dot*/) const { return k_n * xi * std::sqrt(xi); }
  double unclamped_force(double xi, double xi_dot) const { return force(xi, xi_dot); }
  double elastic_force(double xi) const { return k_n * xi * std::sqrt(xi); }
  double elastic_energy(double xi) const { return 0.4 * k_n * xi * xi * std::sqrt(xi); }
  double stiffness(double xi) const { return 1.5 * k_n * std::sqrt(xi); }
  double damping(double /*xi*/) const { return 0.0; }
  double max_overlap(double m_eff, double v) const {
    return std::pow(1.25 * m_eff * v * v / k_n, 0.4);
  }
  double contact_time(double m_eff, double v) const {
    return kHertzTimeConstant * max_overlap(m_eff, v) / v;
  }
};

// Linear spring-dashpot: F = max(0, k_n xi + gamma_n xi_dot) (Cundall & Strack 1979).
struct LinearNormal {
  double k_n;      // N/m
  double gamma_n;  // N s/m
  static constexpr const char* name = "linear";

  double force(double xi, double xi_dot) const {
    return std::max(0.0, k_n * xi + gamma_n * xi_dot);
  }
  double unclamped_force(double xi, double xi_dot) const { return k_n * xi + gamma_n * xi_dot; }
  double elastic_force(double xi) const { return k_n * xi; }
  double elastic_energy(double xi) const { return 0.5 * k_n * xi * xi; }
  double stiffness(double /*xi*/) const { return k_n; }
  double damping(double /*xi*/) const { return gamma_n; }
  double max_overlap(double m_eff, double v) const { return v * std::sqrt(m_eff / k_n); }
  // Half period of the damped oscillator; independent of v.
  double contact_time(double m_eff, double /*v*/) const {
    const double w0sq = k_n / m_eff;
    const double g = gamma_n / (2.0 * m_eff);
    const double wsq = std::max(w0sq - g * g, 1e-300);
    return std::numbers::pi / std::sqrt(wsq);
  }
};

// ---------------------------------------------------------------------------------------------
// Tangential laws. `has_force` false compiles the tangential code out of the force loop;
// `has_history` true is the only case that allocates per-contact state.

struct NoTangential {
  static constexpr bool has_force = false;
  static constexpr bool has_history = false;
  static constexpr const char* name = "none";
};

// The paper's history-free viscous friction capped by Coulomb (Haff & Werner, Powder Technol. 48,
// 239 (1986)): |F_t| = min(kappa_t |v_t|, mu F_n), opposing v_t.
struct ViscousCoulombTangential {
  double kappa_t;  // N s/m
  double mu;       // 1
  static constexpr bool has_force = true;
  static constexpr bool has_history = false;
  static constexpr const char* name = "viscous_coulomb";

  // Force factor c such that F_t = -c * v_t.
  double factor(double v_t_norm, double f_n) const {
    const double viscous = kappa_t * v_t_norm;
    const double cap = mu * f_n;
    if (viscous <= cap) return kappa_t;
    return v_t_norm > 0.0 ? cap / v_t_norm : 0.0;
  }
  // The force for tangential relative velocity v_t (any vector type with norm() and scaling).
  template <class V>
  V force(const V& v_t, double f_n) const {
    return -factor(v_t.norm(), f_n) * v_t;
  }
  // The same law in the plane, where v_t is a scalar along the tangent and the cap a clamp:
  // the force along the tangent. For scalar code (ContactKernel's row kernel) a branch, not
  // min/max, so that where the contact sticks (nearly all of a pile's) the friction does not
  // wait for F_n, which ends the longest chain of the pair force.
  double planar_force(double v_t, double f_n) const {
    const double cap = mu * f_n;
    const double viscous = kappa_t * v_t;
    double f_t = -viscous;
    if (__builtin_expect(std::abs(viscous) > cap, 0)) f_t = viscous > 0 ? -cap : cap;
    return f_t;
  }
  // The same values as a clamp (min and max, no branch), for a loop over pairs that vectorises
  // (ContactKernel's chunks).
  double planar_force_branchless(double v_t, double f_n) const {
    const double cap = mu * f_n;
    return -std::clamp(kappa_t * v_t, -cap, cap);
  }
  // The factor c of F_t = -c v_t from |v_t|^2, for the 3D kernel
  // (ContactKernel::spatial_pair_force): kappa_t |v_t| > mu F_n compared as squares, and both
  // factors computed, the cap's chosen by a select, not a branch, so that a loop over pairs
  // vectorises (where v_t = 0 the cap's factor may be 0/0; it is never the one chosen, since
  // the contact then sticks).
  double factor_from_squared(double v_t_squared, double f_n) const {
    const double cap = mu * f_n;
    const double sliding = cap / std::sqrt(v_t_squared);
    return kappa_t * kappa_t * v_t_squared > cap * cap ? sliding : kappa_t;
  }
};

// Cundall-Strack tangential spring with a dashpot and Coulomb cap; the spring elongation is the
// per-contact history (Cundall & Strack, Geotechnique 29, 47 (1979)).
struct CundallStrackTangential {
  double k_t;      // N/m
  double gamma_t;  // N s/m
  double mu;       // 1
  static constexpr bool has_force = true;
  static constexpr bool has_history = true;
  static constexpr const char* name = "cundall_strack";

  // The force for tangential relative velocity v_t at a contact of normal n, with the contact's
  // spring elongation `spring` (its history). kAdvance: the spring is first turned into the
  // current tangent plane and stretched by dt v_t (a step); false evaluates it as it stands
  // (reports between steps). Past the Coulomb cap the force is scaled onto it and the spring
  // shortened to match (Cundall & Strack 1979).
  template <bool kAdvance, class V>
  V force(const V& v_t, const V& n, double f_n, V& spring, double dt_s) const {
    if constexpr (kAdvance) {
      spring -= spring.dot(n) * n;
      spring += dt_s * v_t;
    }
    V f_t = -k_t * spring - gamma_t * v_t;
    const double cap = mu * f_n;
    const double norm = f_t.norm();
    if (norm > cap) {
      f_t *= (norm > 0.0 ? cap / norm : 0.0);
      spring = -(f_t + gamma_t * v_t) / k_t;
    }
    return f_t;
  }
};

// Effective mass and radius of a contact: the single mixing path for particle-particle and
// particle-wall contacts. A wall enters as inverse mass 0 and inverse radius 0 (infinite), so the
// wall contact is the pair contact with m_eff = m and R_eff = R.
struct EffectivePair {
  double m_eff;  // kg
  double r_eff;  // m
};
inline EffectivePair effective_pair(double inv_mass_i, double inv_mass_j, double inv_radius_i,
                                    double inv_radius_j) {
  return {1.0 / (inv_mass_i + inv_mass_j), 1.0 / (inv_radius_i + inv_radius_j)};
}

}  // namespace granflow

#include "theory/pile_model.hpp"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_min.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_roots.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace granflow::theory {

PileState pile_state(const PileParameters& p, double h, double exit_m, double v) {
  PileState s;
  s.n_per_m2 = p.n_sat_per_m2 * (1 - std::exp(-h / p.h_n_m));
  s.u_m_s = p.a * v * std::exp(-h / p.h_u_m) + std::sqrt(p.c * p.g_m_s2 * exit_m) *
                                                   (1 - p.b * std::exp(-h / p.h_r_m)) *
                                                   std::exp(-h / p.h_d_m);
  if (p.a_p != 0)
    s.u_m_s += p.a_p * std::sqrt(p.g_m_s2 * exit_m) * (h / p.h_p_m) * std::exp(1 - h / p.h_p_m);
  s.sigma_m_s = p.s * v * std::exp(-h / p.h_s_m) + p.sigma_floor_m_s;
  return s;
}

double exit_measure(int dimension, double exit_m) {
  if (dimension == 2) return exit_m;
  if (dimension == 3) return std::numbers::pi / 4 * exit_m * exit_m;
  throw std::invalid_argument("pile model: dimension must be 2 or 3, got " +
                              std::to_string(dimension));
}

double effusion_flux(double n, double area, double u, double sigma) {
  if (sigma <= 0) return n * area * std::max(u, 0.0);
  const double z = u / sigma;
  return n * area * (u * gsl_cdf_ugaussian_P(z) + sigma * gsl_ran_ugaussian_pdf(z));
}

double dilute_flux(const PileParameters& p, double h, double exit_m, double v) {
  const PileState s = pile_state(p, h, exit_m, v);
  return effusion_flux(s.n_per_m2, exit_measure(p.dimension, exit_m), s.u_m_s, s.sigma_m_s);
}

FluxMaximum max_dilute_flux(const PileParameters& p, double exit_m, double v, double h_limit) {
  // Coarse scan to bracket the global maximum, then Brent on -Q.
  const int n = 400;
  int best = 1;
  double qbest = -1;
  for (int k = 1; k <= n; ++k) {
    const double q = dilute_flux(p, h_limit * k / n, exit_m, v);
    if (q > qbest) {
      qbest = q;
      best = k;
    }
  }
  if (best == n) return {qbest, h_limit};  // still rising at the limit
  struct Ctx {
    const PileParameters* p;
    double d, v;
  } ctx{&p, exit_m, v};
  gsl_function f;
  f.function = [](double h, void* c) {
    auto* x = static_cast<Ctx*>(c);
    return -dilute_flux(*x->p, h, x->d, x->v);
  };
  f.params = &ctx;
  const double lo = h_limit * (best - 1) / n, hi = h_limit * (best + 1) / n;
  double mid = h_limit * best / n;
  if (best == 1) {
    // Refine the bracket near zero: the maximum lies in (0, 2 h_limit/n).
    mid = 0.5 * hi;
    if (-f.function(mid, &ctx) <= -f.function(hi / 2 + hi / 4, &ctx)) mid = 0.75 * hi;
  }
  gsl_min_fminimizer* m = gsl_min_fminimizer_alloc(gsl_min_fminimizer_brent);
  gsl_error_handler_t* old = gsl_set_error_handler_off();
  FluxMaximum out{qbest, mid};
  if (gsl_min_fminimizer_set(m, &f, mid, std::max(lo, 1e-12), hi) == GSL_SUCCESS) {
    for (int it = 0; it < 200; ++it) {
      gsl_min_fminimizer_iterate(m);
      const double a = gsl_min_fminimizer_x_lower(m), b = gsl_min_fminimizer_x_upper(m);
      if (gsl_min_test_interval(a, b, 1e-14, 1e-12) == GSL_SUCCESS) break;
    }
    out.h_at_max_m = gsl_min_fminimizer_x_minimum(m);
    out.q_max_per_s = -gsl_min_fminimizer_f_minimum(m);
  }
  gsl_set_error_handler(old);
  gsl_min_fminimizer_free(m);
  return out;
}

double critical_exit_size(const PileParameters& p, double inflow, double v, double d_lo,
                          double d_hi) {
  struct Ctx {
    const PileParameters* p;
    double q, v;
  } ctx{&p, inflow, v};
  gsl_function f;
  f.function = [](double d, void* c) {
    auto* x = static_cast<Ctx*>(c);
    return max_dilute_flux(*x->p, d, x->v).q_max_per_s - x->q;
  };
  f.params = &ctx;
  const double flo = f.function(d_lo, &ctx), fhi = f.function(d_hi, &ctx);
  if (flo * fhi > 0) {
    std::ostringstream o;
    o << "no critical exit size in [" << d_lo << ", " << d_hi << "] m: Q_max - Q_in is " << flo
      << " and " << fhi << " grains/s at the ends";
    throw std::domain_error(o.str());
  }
  gsl_root_fsolver* s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
  gsl_root_fsolver_set(s, &f, d_lo, d_hi);
  double root = 0.5 * (d_lo + d_hi);
  for (int it = 0; it < 200; ++it) {
    gsl_root_fsolver_iterate(s);
    root = gsl_root_fsolver_root(s);
    if (gsl_root_test_interval(gsl_root_fsolver_x_lower(s), gsl_root_fsolver_x_upper(s), 1e-13,
                               1e-12) == GSL_SUCCESS)
      break;
  }
  gsl_root_fsolver_free(s);
  return root;
}

}  // namespace granflow::theory

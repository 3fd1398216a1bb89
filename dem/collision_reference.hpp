// Independent reference for a binary normal collision: the ODE m_eff xi'' = -F(xi, xi')
// integrated with GSL's embedded Runge-Kutta Prince-Dormand (8,9) at tight tolerance, ended when
// the force returns to zero (the clamped law) or xi returns to zero.
#pragma once

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <cmath>
#include <functional>
#include <stdexcept>

namespace granflow {

struct CollisionReference {
  double restitution;
  double duration_s;
};

inline CollisionReference reference_collision(const std::function<double(double, double)>& force,
                                              double m_eff, double v, double t_guess) {
  struct Ctx {
    const std::function<double(double, double)>* f;
    double m;
  } ctx{&force, m_eff};
  auto rhs = [](double, const double y[], double dydt[], void* params) -> int {
    auto* c = static_cast<Ctx*>(params);
    dydt[0] = y[1];
    dydt[1] = -(*c->f)(std::max(y[0], 0.0), y[1]) / c->m;
    return GSL_SUCCESS;
  };
  gsl_odeiv2_system sys{rhs, nullptr, 2, &ctx};
  const double h0 = t_guess * 1e-6;
  gsl_odeiv2_driver* drv =
      gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, h0, 1e-14, 0.0);
  double y[2] = {0.0, v};
  double t = 0.0;
  const double dt = t_guess * 1e-4;
  double y_prev[2] = {y[0], y[1]};
  double t_prev = 0.0;
  for (int k = 0; k < 10'000'000; ++k) {
    y_prev[0] = y[0];
    y_prev[1] = y[1];
    t_prev = t;
    if (gsl_odeiv2_driver_apply(drv, &t, t + dt, y) != GSL_SUCCESS) break;
    const bool ended = y[0] <= 0.0 || (k > 10 && force(y[0], y[1]) <= 0.0);
    if (ended) {
      // Bisect the end inside [t_prev, t] on a fresh driver for accuracy.
      double lo = 0.0, hi = t - t_prev;
      double ylo[2] = {y_prev[0], y_prev[1]};
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        double ym[2] = {ylo[0], ylo[1]};
        double tm = 0.0;
        gsl_odeiv2_driver_reset(drv);
        gsl_odeiv2_driver_apply(drv, &tm, mid, ym);
        const bool e2 = ym[0] <= 0.0 || force(ym[0], ym[1]) <= 0.0;
        if (e2) {
          hi = mid;
          y[0] = ym[0];
          y[1] = ym[1];
        } else {
          lo = mid;
        }
      }
      gsl_odeiv2_driver_free(drv);
      return {-y[1] / v, t_prev + hi};
    }
  }
  gsl_odeiv2_driver_free(drv);
  throw std::runtime_error("reference_collision: contact did not end");
}

// Mueller & Poeschel, PRE 84, 021302 (2011): [1/4] Pade approximant of e(beta^{1/2} v^{1/10})
// (physics.md 1.5).
inline double restitution_pade(double beta, double v) {
  const double x = std::sqrt(beta) * std::pow(v, 0.1);
  return (1 + 0.501086 * x) /
         (1 + 0.501086 * x + 1.15345 * x * x + 0.577977 * x * x * x + 0.532178 * x * x * x * x);
}

}  // namespace granflow

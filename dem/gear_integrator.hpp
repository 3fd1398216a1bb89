// Gear's 6-value predictor-corrector (Allen & Tildesley, Computer Simulation of Liquids (1987),
// app. E), as older DEM codes used. The state holds scaled derivatives r_k = dt^k/k! x^(k) for
// k = 2..5 and w_k = dt^k/k! w^(k) for k = 1..4; x, v and w live in the particles. The forces
// are evaluated at the predicted x and v, so the damping and friction see the predicted
// velocity; the corrector coefficients are those for velocity-dependent forces (c0 = 3/16
// rather than 3/20) and, for the spins (a first-order equation), the 5-value set.
//
// The loops are orphaned `omp for`s: inside the simulation's parallel region they are shared
// among its threads, outside one they run on the calling thread.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "dem/particles.hpp"
#include "dem/state_archive.hpp"

namespace granflow {

template <int D>
class GearIntegrator {
 public:
  bool empty() const { return state_.empty(); }

  // Particle i's derivatives: higher ones zero, the acceleration from its current force.
  void add(const Particles<D>& p, std::size_t i, double dt) {
    State s;
    s.r.fill(Vec<D>::Zero());
    s.w.fill(zero_spin<D>());
    s.r[0] = (0.5 * dt * dt * p.inv_mass[i]) * p.f[i];
    s.w[0] = (dt * p.inv_inertia[i]) * p.tau[i];
    state_.push_back(s);
  }
  // From the forces just computed, for every particle.
  void start(const Particles<D>& p, double dt) {
    state_.clear();
    for (std::size_t i = 0; i < p.size(); ++i) add(p, i, dt);
  }
  // Particles set by hand since the last step.
  void catch_up(const Particles<D>& p, double dt) {
    while (state_.size() < p.size()) add(p, state_.size(), dt);
  }
  // As Particles::swap_remove(i).
  void swap_remove(std::size_t i) {
    if (state_.empty()) return;
    state_[i] = state_.back();
    state_.pop_back();
  }
  // After a list build re-ordered the particles (new slot k holds old slot order[k]).
  void permute(const std::vector<std::uint32_t>& order) {
    if (state_.empty()) return;
    std::vector<State> permuted(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) permuted[k] = state_[order[k]];
    state_.swap(permuted);
  }

  // The predictor: x, v, w and the predicted velocities (spins only with kSpins) forward by
  // Taylor series; with check_displacement the largest squared displacement from `ref` into
  // my_max_disp2.
  template <bool kSpins>
  void predict(Particles<D>& p, Vec<D>* vp, Spin<D>* wp, double dt, const Vec<D>* ref,
               bool check_displacement, double& my_max_disp2) {
    const std::size_t n = p.size();
    const double inv_dt = 1 / dt;
    double m = 0.0;
#pragma omp for schedule(static) nowait
    for (std::size_t i = 0; i < n; ++i) {
      auto& [r2, r3, r4, r5] = state_[i].r;
      const Vec<D> r1 = dt * p.v[i];
      p.x[i] += r1 + r2 + r3 + r4 + r5;
      p.v[i] = (r1 + 2 * r2 + 3 * r3 + 4 * r4 + 5 * r5) * inv_dt;
      r2 += 3 * r3 + 6 * r4 + 10 * r5;
      r3 += 4 * r4 + 10 * r5;
      r4 += 5 * r5;
      vp[i] = p.v[i];
      auto& [w1, w2, w3, w4] = state_[i].w;
      p.w[i] += w1 + w2 + w3 + w4;
      w1 += 2 * w2 + 3 * w3 + 4 * w4;
      w2 += 3 * w3 + 6 * w4;
      w3 += 4 * w4;
      if constexpr (kSpins) wp[i] = p.w[i];
      if (check_displacement) m = std::max(m, (p.x[i] - ref[i]).squaredNorm());
    }
    my_max_disp2 = m;
  }

  // The corrector with each particle's total force and torque, which `take_totals(i, f, t)`
  // gives (and stores in the particles' f and tau here).
  template <class TakeTotals>
  void correct(Particles<D>& p, double dt, TakeTotals&& take_totals) {
    constexpr double c0 = 3.0 / 16, c1 = 251.0 / 360, c3 = 11.0 / 18, c4 = 1.0 / 6, c5 = 1.0 / 60;
    constexpr double s0 = 251.0 / 720, s2 = 11.0 / 12, s3 = 1.0 / 3, s4 = 1.0 / 24;
    const std::size_t n = p.size();
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      Vec<D> f;
      Spin<D> t;
      take_totals(i, f, t);
      p.f[i] = f;
      p.tau[i] = t;
      auto& [r2, r3, r4, r5] = state_[i].r;
      const Vec<D> delta = (0.5 * dt * dt * p.inv_mass[i]) * f - r2;
      p.x[i] += c0 * delta;
      p.v[i] += (c1 / dt) * delta;
      r2 += delta;
      r3 = flush_subnormal(r3 + c3 * delta);
      r4 = flush_subnormal(r4 + c4 * delta);
      r5 = flush_subnormal(r5 + c5 * delta);
      auto& [w1, w2, w3, w4] = state_[i].w;
      const Spin<D> dw = (dt * p.inv_inertia[i]) * t - w1;
      p.w[i] += s0 * dw;
      w1 += dw;
      w2 = flush_subnormal(w2 + s2 * dw);
      w3 = flush_subnormal(w3 + s3 * dw);
      w4 = flush_subnormal(w4 + s4 * dw);
    }
  }

  void visit_state(StateArchive& a) {
    a.items("sim.gear", state_);
  }

 private:
  struct State {
    std::array<Vec<D>, 4> r;
    std::array<Spin<D>, 4> w;
  };

  // Under constant forces (free flight) the corrector drives the higher derivatives
  // geometrically towards zero, through the subnormal range, where every operation on them costs
  // ~100 cycles: measured, free-flying grains made the Gear step 2.7x slower. Far below any
  // physical scale they are set to zero.
  static double flush_subnormal(double x) {
    return std::abs(x) < 1e-250 ? 0.0 : x;
  }
  static Vec<D> flush_subnormal(const Vec<D>& x) {
    return x.unaryExpr([](double c) { return std::abs(c) < 1e-250 ? 0.0 : c; });
  }

  std::vector<State> state_;
};

}  // namespace granflow

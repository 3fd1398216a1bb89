// A head-on binary collision run through the engine itself (Simulation::step): two equal grains,
// or one grain against a wall segment (m_eff = m). Used by the collision tests, the convergence
// ladder and the stability checks. Contact begins when the gap closes and ends when the normal
// force returns to zero (clamped laws) or the overlap does; both instants are interpolated
// linearly between steps.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>

#include "dem/simulation.hpp"

namespace granflow {

struct CollisionSetup {
  double radius_m = 1e-3;
  double mass_kg = 1.6085e-5;  // R = 1 mm sphere at 3840 kg/m^3 (physics.md 1.3)
  double speed_m_s = 1.0;      // normal relative speed at impact
  bool wall = false;
  double dt_s = 1e-8;
  double initial_overlap_m = 0.0;    // > 0: start already overlapped, at rest relative
  double velocity_prediction = 1.0;  // SimulationConfig::velocity_prediction
  Integrator integrator = Integrator::velocity_verlet;
};

struct CollisionOutcome {
  double restitution = 0;  // outgoing / incoming normal relative speed
  double duration_s = 0;   // contact duration
  double max_overlap_m = 0;
  double energy_ratio = 0;  // kinetic energy after / before
  double min_normal_force_N =
      0;  // most negative normal force the engine applied (0: never attractive)
  bool finite = true;
  double wall_s = 0;
  long steps = 0;
};

template <class Normal>
CollisionOutcome run_binary_collision(const Normal& law, const CollisionSetup& c) {
  const auto t0 = std::chrono::steady_clock::now();
  const double r = c.radius_m, m = c.mass_kg, inertia = 0.4 * m * r * r, v = c.speed_m_s;
  const double m_eff = c.wall ? m : 0.5 * m;
  SimulationConfig<2> cfg;
  cfg.dt_s = c.dt_s;
  cfg.skin_m = 0.5 * r;
  cfg.velocity_prediction = c.velocity_prediction;
  cfg.integrator = c.integrator;
  std::vector<Wall<2>> walls;
  if (c.wall)
    walls.emplace_back(Vec<2>(-1.0, 0.0), std::array<Vec<2>, 1>{Vec<2>(2.0, 0.0)}, "floor");
  Simulation<2, Normal, NoTangential> sim(law, NoTangential{}, cfg, walls);
  // Start a few steps before contact (or overlapped by initial_overlap_m).
  const double gap = c.initial_overlap_m > 0 ? -c.initial_overlap_m : 3.0 * v * c.dt_s;
  if (c.wall) {
    sim.add_particle(Vec<2>(0.0, r + gap), Vec<2>(0.0, -v), r, m, inertia, 0);
  } else {
    sim.add_particle(Vec<2>(-r - gap / 2, 0.0), Vec<2>(v / 2, 0.0), r, m, inertia, 0);
    sim.add_particle(Vec<2>(r + gap / 2, 0.0), Vec<2>(-v / 2, 0.0), r, m, inertia, 1);
  }
  sim.prime();
  const double e0 = std::max(sim.kinetic_energy(), 1e-300);
  auto state = [&](double& xi, double& xi_dot) {
    const auto& p = sim.particles();
    if (c.wall) {
      xi = r - p.x[0].y();
      xi_dot = -p.v[0].y();
    } else {
      xi = 2 * r - (p.x[1].x() - p.x[0].x());
      xi_dot = -(p.v[1].x() - p.v[0].x());
    }
  };
  // Normal force the engine applied on grain 0 (positive: repulsive).
  auto applied = [&] {
    const auto& p = sim.particles();
    return c.wall ? p.f[0].y() : -p.f[0].x();
  };
  CollisionOutcome out;
  double xi, xid;
  state(xi, xid);
  const double t_c = law.contact_time(m_eff, std::max(v, 1e-3));
  const long max_steps = static_cast<long>(50 * t_c / c.dt_s) + 1000;
  double t_start = xi > 0 ? 0.0 : -1.0, t_end = -1;
  double prev_xi = xi, prev_f = xi > 0 ? law.unclamped_force(xi, xid) : 0.0, prev_t = sim.time();
  long k = 0;
  for (; k < max_steps && t_end < 0; ++k) {
    sim.step();
    state(xi, xid);
    if (!std::isfinite(xi) || !std::isfinite(xid)) {
      out.finite = false;
      break;
    }
    out.max_overlap_m = std::max(out.max_overlap_m, xi);
    out.min_normal_force_N = std::min(out.min_normal_force_N, applied());
    const double f = xi > 0 ? law.unclamped_force(xi, xid) : 0.0;
    const double h = sim.time() - prev_t;
    if (t_start < 0) {
      if (xi > 0) t_start = prev_t + h * (-prev_xi) / (xi - prev_xi);
    } else if (xi <= 0) {
      t_end = prev_t + h * prev_xi / (prev_xi - xi);
    } else if (f <= 0 && prev_f > 0) {
      t_end = prev_t + h * prev_f / (prev_f - f);
    }
    prev_xi = xi;
    prev_f = f;
    prev_t = sim.time();
  }
  // Let the grains separate before reading the outgoing speed.
  const long settle = static_cast<long>(2 * t_c / c.dt_s) + 10;
  for (long j = 0; j < settle && out.finite; ++j) {
    sim.step();
    out.min_normal_force_N = std::min(out.min_normal_force_N, applied());
  }
  state(xi, xid);
  out.finite = out.finite && std::isfinite(xid);
  out.restitution = v > 0 ? -xid / v : std::abs(xid);
  out.duration_s = t_end - t_start;
  out.energy_ratio = sim.kinetic_energy() / e0;
  out.steps = k + settle;
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace granflow

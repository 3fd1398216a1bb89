// Integrator and single-grain mechanics through the engine, in 2D and 3D: free fall and ballistic
// flight (exact for velocity Verlet under constant force), static overlap on a wall, sliding to
// rolling at 5/7 of the initial speed, and the Coulomb cap at every step.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dem/simulation.hpp"
#include "tests/max_counting_nan.hpp"

using granflow::test_util::max_counting_nan;

using namespace granflow;

namespace {
constexpr double kR = 1e-3;                                                  // m
constexpr double kM = 4.0 / 3.0 * std::numbers::pi * kR * kR * kR * 3840.0;  // kg
constexpr double kI = 0.4 * kM * kR * kR;                                    // sphere
constexpr double kG = 9.8;                                                   // m/s^2, paper

template <int D>
Vec<D> down() {
  Vec<D> g = Vec<D>::Zero();
  g[1] = -kG;
  return g;
}

template <int D>
Wall<D> floor_wall() {
  std::array<Vec<D>, D - 1> e;
  Vec<D> o = Vec<D>::Zero();
  o[0] = -1.0;
  e[0] = Vec<D>::Zero();
  e[0][0] = 2.0;
  if constexpr (D == 3) {
    o[2] = -1.0;
    e[1] = Vec<D>(0.0, 0.0, 2.0);
  }
  return Wall<D>(o, e, "floor");
}
}  // namespace

template <int D>
void check_ballistic(Integrator integrator = Integrator::velocity_verlet) {
  SimulationConfig<D> cfg;
  cfg.integrator = integrator;
  cfg.dt_s = 1e-4;
  cfg.gravity_m_s2 = down<D>();
  Simulation<D, HertzNormal, NoTangential> sim(HertzNormal{5e9}, NoTangential{}, cfg);
  Vec<D> x0 = Vec<D>::Zero(), v0 = Vec<D>::Zero();
  v0[0] = 1.5;
  v0[1] = 2.0;
  sim.add_particle(x0, v0, kR, kM, kI, 0);
  sim.prime();
  for (int k = 0; k < 5000; ++k) sim.step();
  const double t = sim.time();
  const Vec<D> x = x0 + v0 * t + 0.5 * down<D>() * t * t;
  const Vec<D> v = v0 + down<D>() * t;
  // Verlet and Gear are exact for constant acceleration: only rounding remains.
  EXPECT_LT((sim.particles().x[0] - x).norm(), 1e-12 * (1 + x.norm()));
  EXPECT_LT((sim.particles().v[0] - v).norm(), 1e-12 * (1 + v.norm()));
}
TEST(Integrator, BallisticExact2D) {
  check_ballistic<2>();
}
TEST(Integrator, BallisticExact3D) {
  check_ballistic<3>();
}
TEST(Integrator, BallisticExactGear2D) {
  check_ballistic<2>(Integrator::gear5);
}
TEST(Integrator, BallisticExactGear3D) {
  check_ballistic<3>(Integrator::gear5);
}

template <int D>
void check_resting_overlap() {
  const KuwabaraKonoNormal law{5e9, 300};
  SimulationConfig<D> cfg;
  cfg.dt_s = 1e-6;
  cfg.gravity_m_s2 = down<D>();
  cfg.skin_m = 0.2 * kR;
  Simulation<D, KuwabaraKonoNormal, NoTangential> sim(law, NoTangential{}, cfg, {floor_wall<D>()});
  Vec<D> x = Vec<D>::Zero();
  x[1] = kR;  // just touching, at rest: it sinks and the damping settles it
  sim.add_particle(x, Vec<D>::Zero(), kR, kM, kI, 0);
  sim.prime();
  for (int k = 0; k < 100000; ++k) sim.step();
  const double overlap = kR - sim.particles().x[0].y();
  const double expected = std::pow(kM * kG / law.k_n, 2.0 / 3.0);  // k xi^{3/2} = m g
  EXPECT_NEAR(overlap / expected, 1.0, 1e-4);
  EXPECT_LT(std::abs(sim.particles().v[0].y()), 1e-7);
}
TEST(Integrator, RestingOverlap2D) {
  check_resting_overlap<2>();
}
TEST(Integrator, RestingOverlap3D) {
  check_resting_overlap<3>();
}

template <int D>
void check_slide_to_roll() {
  const KuwabaraKonoNormal law{5e9, 300};
  const ViscousCoulombTangential tan{0.3, 0.2};  // paper
  SimulationConfig<D> cfg;
  cfg.dt_s = 1e-6;
  cfg.gravity_m_s2 = down<D>();
  cfg.skin_m = 0.2 * kR;
  Simulation<D, KuwabaraKonoNormal, ViscousCoulombTangential> sim(law, tan, cfg, {floor_wall<D>()});
  const double v0 = 0.5;
  Vec<D> x = Vec<D>::Zero(), v = Vec<D>::Zero();
  x[0] = -0.5;
  x[1] = kR - std::pow(kM * kG / law.k_n, 2.0 / 3.0);  // at its static overlap
  v[0] = v0;
  sim.add_particle(x, v, kR, kM, kI, 0);
  sim.prime();
  const double t_roll = 2 * v0 / (7 * tan.mu * kG);  // sliding ends when v = omega R
  double max_cap_violation = 0.0;
  double v_at_half = 0.0;
  const auto steps = static_cast<int>(1.5 * t_roll / cfg.dt_s);
  for (int k = 0; k < steps; ++k) {
    sim.step();
    const auto& p = sim.particles();
    const double fn = p.f[0].y() + kM * kG;  // wall normal force
    double ft = p.f[0].x();
    if constexpr (D == 3) ft = std::hypot(p.f[0].x(), p.f[0].z());
    max_cap_violation = max_counting_nan(max_cap_violation, std::abs(ft) - tan.mu * fn);
    if (k == steps / 3) v_at_half = p.v[0].x();
  }
  // Coulomb cap at every step (to rounding of the force sum).
  EXPECT_LE(max_cap_violation, 1e-12);
  // While sliding the deceleration is mu g.
  const double t_half = (steps / 3 + 1) * cfg.dt_s;
  EXPECT_NEAR(v_at_half, v0 - tan.mu * kG * t_half, 1e-4 * v0);
  const auto& p = sim.particles();
  EXPECT_NEAR(p.v[0].x() / v0, 5.0 / 7.0, 1e-4);
  double w = 0;
  if constexpr (D == 2)
    w = p.w[0];
  else
    w = p.w[0].z();
  EXPECT_NEAR(-w * kR / p.v[0].x(), 1.0, 1e-4);  // rolling without slipping
}
TEST(Integrator, SlideToRoll2D) {
  check_slide_to_roll<2>();
}
TEST(Integrator, SlideToRoll3D) {
  check_slide_to_roll<3>();
}

TEST(Integrator, ElasticHertzCollision3D) {
  // The 2D collision suite (test_collisions) in 3D along a diagonal: duration and energy.
  const HertzNormal law{5e9};
  const double v = 1.0, m_eff = 0.5 * kM;
  const double t_c = 3.218065 * std::pow(m_eff / law.k_n, 0.4) * std::pow(v, -0.2);
  SimulationConfig<3> cfg;
  cfg.dt_s = t_c / 1000;
  cfg.skin_m = 0.5 * kR;
  Simulation<3, HertzNormal, NoTangential> sim(law, NoTangential{}, cfg);
  const Vec<3> n = Vec<3>(1, 2, 2) / 3.0;
  const double gap = 1e-8;
  sim.add_particle(-(kR + gap) * n, 0.5 * v * n, kR, kM, kI, 0);
  sim.add_particle((kR + gap) * n, -0.5 * v * n, kR, kM, kI, 1);
  sim.prime();
  const double e0 = sim.kinetic_energy();
  int steps_in_contact = 0;
  for (int k = 0; k < 3000; ++k) {
    sim.step();
    const auto& p = sim.particles();
    if ((p.x[1] - p.x[0]).norm() < 2 * kR) ++steps_in_contact;
  }
  EXPECT_NEAR(steps_in_contact * cfg.dt_s / t_c, 1.0, 3e-3);
  EXPECT_NEAR(sim.kinetic_energy() / e0, 1.0, 1e-6);
  const auto& p = sim.particles();
  EXPECT_NEAR((p.v[1] - p.v[0]).dot(n), v, 1e-6);
}

// The Cundall-Strack tangential spring: the only law with contact history. Sliding still ends in
// rolling at 5/7 of the initial speed (the tangential impulse fixes it, whatever the law), the
// Coulomb cap holds at every step, and the history survives neighbour-list rebuilds and particle
// re-ordering (rebuilding every step changes nothing beyond rounding).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dem/simulation.hpp"
#include "tests/max_counting_nan.hpp"

using granflow::test_util::max_counting_nan;

using namespace granflow;

namespace {
constexpr double kR = 1e-3;
constexpr double kM = 4.0 / 3.0 * std::numbers::pi * kR * kR * kR * 3840.0;
constexpr double kI = 0.4 * kM * kR * kR;
const KuwabaraKonoNormal kNormal{5e9, 300};
const CundallStrackTangential kSpring{2e6, 0.0, 0.2};
}  // namespace

TEST(History, CundallStrackSlideToRoll) {
  SimulationConfig<2> cfg;
  cfg.dt_s = 2e-7;
  cfg.gravity_m_s2 = Vec<2>(0, -9.8);
  cfg.skin_m = 2e-4;
  std::vector<Wall<2>> floor{Wall<2>(Vec<2>(-1, 0), {Vec<2>(2, 0)}, "floor")};
  Simulation<2, KuwabaraKonoNormal, CundallStrackTangential> sim(kNormal, kSpring, cfg, floor);
  const double v0 = 0.3;
  sim.add_particle(Vec<2>(-0.5, kR - std::pow(kM * 9.8 / kNormal.k_n, 2.0 / 3.0)), Vec<2>(v0, 0),
                   kR, kM, kI, 0);
  sim.prime();
  double worst = 0;
  const int steps = static_cast<int>(1.5 * 2 * v0 / (7 * 0.2 * 9.8) / cfg.dt_s);
  for (int k = 0; k < steps; ++k) {
    sim.step();
    const auto& p = sim.particles();
    worst = max_counting_nan(worst, std::abs(p.f[0].x()) - 0.2 * (p.f[0].y() + kM * 9.8));
  }
  EXPECT_LE(worst, 1e-12);
  const auto& p = sim.particles();
  // The spring leaves a small elastic oscillation of the contact point; its amplitude bounds
  // the tolerance.
  EXPECT_NEAR(p.v[0].x() / v0, 5.0 / 7.0, 2e-3);
}

TEST(History, SurvivesRebuildsAndReordering) {
  // An oblique collision of two grains (impact parameter 0.6 d) with friction; with a skin of
  // 1e-12 m the list is rebuilt (and the particles re-ordered) at every step.
  auto collide = [](double skin) {
    SimulationConfig<2> cfg;
    cfg.dt_s = 5e-9;
    cfg.skin_m = skin;
    Simulation<2, KuwabaraKonoNormal, CundallStrackTangential> sim(kNormal, kSpring, cfg);
    sim.add_particle(Vec<2>(-0.801 * kR, -0.6 * kR), Vec<2>(0.5, 0), kR, kM, kI, 0);
    sim.add_particle(Vec<2>(0.801 * kR, 0.6 * kR), Vec<2>(-0.5, 0), kR, kM, kI, 1);
    sim.prime();
    for (int k = 0; k < 4000; ++k) sim.step();
    return std::make_pair(sim, sim.neighbour_builds());
  };
  auto [a, builds_a] = collide(5e-4);
  auto [b, builds_b] = collide(1e-12);
  EXPECT_LT(builds_a, 3u);
  EXPECT_GT(builds_b, 3000u);
  auto by_id = [](const auto& sim, std::int64_t id) {
    const auto& p = sim.particles();
    return p.id[0] == id ? 0u : 1u;
  };
  for (std::int64_t id : {0, 1}) {
    const auto ia = by_id(a, id), ib = by_id(b, id);
    EXPECT_NEAR(a.particles().v[ia].x(), b.particles().v[ib].x(), 1e-10);
    EXPECT_NEAR(a.particles().v[ia].y(), b.particles().v[ib].y(), 1e-10);
    EXPECT_NEAR(a.particles().w[ia], b.particles().w[ib], 1e-6);
    // Friction acted: the grains spin.
    EXPECT_GT(std::abs(a.particles().w[ia]), 1.0);
  }
}

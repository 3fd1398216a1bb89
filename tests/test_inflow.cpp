// Insertion: never creates an overlap (with grains or walls), queues what does not fit and
// reports the shortfall; the fixed-N mode re-inserts exactly what leaves; grain mass and inertia
// follow the chosen shape.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dem/channel.hpp"
#include "dem/inflow.hpp"
#include "dem/simulation.hpp"

using namespace granflow;

namespace {
using Sim = Simulation<2, KuwabaraKonoNormal, NoTangential>;

Sim make_sim(const Channel<2>& ch) {
  SimulationConfig<2> c;
  c.dt_s = 1e-7;
  c.gravity_m_s2 = Vec<2>(0, -9.8);
  return Sim(KuwabaraKonoNormal{5e9, 300}, NoTangential{}, c, ch.walls);
}

double min_gap_over_contact(const Particles<2>& p, const Channel<2>& ch) {
  double worst = 1e300;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j)
      worst = std::min(worst, (p.x[i] - p.x[j]).norm() / (p.radius[i] + p.radius[j]));
    for (const auto& w : ch.walls) worst = std::min(worst, w.distance(p.x[i]) / p.radius[i]);
  }
  return worst;
}
}  // namespace

TEST(Inflow, CrowdedBandQueuesAndNeverOverlaps) {
  const Channel<2> ch = build_channel<2>(0.06, 0.3, 0.018, 0);
  Sim sim = make_sim(ch);
  Inflow<2>::Config ic;
  ic.rate_per_s = 1e6;  // 100 grains per 1e-4 s pass: far more than a 5 mm band holds
  ic.band_lo = Vec<2>(0, 0.295);
  ic.band_hi = Vec<2>(0.06, 0.3);
  ic.max_attempts = 200;
  const GrainSpec g{5e-4, 1e-3, 3840, false, 0};  // polydisperse, radius ratio 2
  Inflow<2> inflow(ic, g, 3);
  double e = 0;
  for (int pass = 1; pass <= 20; ++pass) inflow.pass(sim, pass * 1e-4, 0, e, Vec<2>::Zero());
  const auto& p = sim.particles();
  EXPECT_EQ(static_cast<std::int64_t>(p.size()), inflow.inserted());
  // A 60 x 5 mm band holds at most ~100 grains of these sizes; 2000 were due.
  EXPECT_LT(inflow.inserted(), 150);
  EXPECT_GT(inflow.queued(), 1800);
  EXPECT_GT(inflow.failed_attempts(), 0);
  EXPECT_GE(min_gap_over_contact(p, ch), 1.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_GE(p.radius[i], 5e-4);
    EXPECT_LE(p.radius[i], 1e-3);
  }
}

TEST(Inflow, FixedModeReinsertsWhatLeaves) {
  const Channel<2> ch = build_channel<2>(0.06, 0.3, 0.018, 0);
  Sim sim = make_sim(ch);
  Inflow<2>::Config ic;
  ic.rate_per_s = 1e5;
  ic.band_lo = Vec<2>(0, 0.2);
  ic.band_hi = Vec<2>(0.06, 0.3);
  ic.fixed_n = 50;
  Inflow<2> inflow(ic, GrainSpec{1e-3, 1e-3, 3840, false, 0}, 5);
  double e = 0;
  inflow.pass(sim, 1e-3, 0, e, Vec<2>::Zero());  // 100 due, none present yet
  EXPECT_EQ(sim.particles().size(), 100u);       // the threshold is checked before a pass
  inflow.pass(sim, 2e-3, 0, e, Vec<2>::Zero());
  EXPECT_TRUE(inflow.fixed_mode());
  EXPECT_EQ(sim.particles().size(), 100u);  // no rate inflow any more
  inflow.pass(sim, 3e-3, 7, e, Vec<2>::Zero());
  EXPECT_EQ(sim.particles().size(), 107u);  // 7 left (removed elsewhere), 7 re-inserted
  EXPECT_EQ(inflow.inserted(), 107);
  EXPECT_EQ(inflow.inserted_by_rate(), 100);
}

TEST(Inflow, MassAndInertiaFollowTheShape) {
  const double r = 1e-3, rho = 3840;
  const GrainSpec sphere{r, r, rho, false, 0};
  EXPECT_NEAR(sphere.mass(r), 1.6085e-5, 1e-9);  // physics.md 1.3
  EXPECT_NEAR(sphere.inertia(r), 0.4 * sphere.mass(r) * r * r, 1e-20);
  const GrainSpec disc{r, r, rho, true, 2e-3};
  EXPECT_NEAR(disc.mass(r), std::numbers::pi * r * r * 2e-3 * rho, 1e-15);
  EXPECT_NEAR(disc.inertia(r), 0.5 * disc.mass(r) * r * r, 1e-20);
}

// A pour of 10^4 grains into a closed channel with the paper's contact law. The paper's 60 mm
// channel cannot hold 10^4 grains of R = 1 mm (they need about 0.035 m^2), so the box is 300 mm
// wide. Stiffness softened by f = 300 (k_n / f, kappa_n f^(-3/5), kappa_t f^(-2/5): binary
// collisions keep their restitution, physics.md 7) to fit CI's time; overlaps then grow as
// f^(2/5) = 9.8 times, so the grains start from loose hexagonal rows (0.05 mm gaps) rather than
// falling from the top: the top row drops about 3 mm. (At f = 500 the largest overlap reached
// 1.02% R in one realisation, on the 1% limit.) Checks: no grain crosses a wall, max
// overlap below 1% of R throughout, the pile comes to rest, and (closed exit, static pile) the
// walls carry the weight.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "dem/channel.hpp"
#include "dem/rng.hpp"
#include "dem/simulation.hpp"
#include "tests/max_counting_nan.hpp"

using granflow::test_util::max_counting_nan;

using namespace granflow;

TEST(Pour, TenThousandGrainsSettleInClosedChannel) {
  constexpr double kR = 1e-3, kRho = 3840, kG = 9.8, kF = 300;
  const double m = 4.0 / 3.0 * std::numbers::pi * kR * kR * kR * kRho;
  const KuwabaraKonoNormal normal{5e9 / kF, 300 * std::pow(kF, -0.6)};
  const ViscousCoulombTangential tangential{0.3 * std::pow(kF, -0.4), 0.2};
  const double w = 0.3, l = 0.25;
  const Channel<2> ch = build_channel<2>(w, l, 0.0, 0.0);
  SimulationConfig<2> cfg;
  // t_contact / 25 at 2 m/s, above any impact speed of this pour (drop heights below 2 cm).
  // Every check below passed unchanged at t_contact / 50, which cost this test (the suite's
  // longest) twice the time: 208 s on a free core (2026-12-21).
  cfg.dt_s = normal.contact_time(0.5 * m, 2.0) / 25;
  cfg.gravity_m_s2 = Vec<2>(0, -kG);
  cfg.skin_m = 2e-4;
  Simulation<2, KuwabaraKonoNormal, ViscousCoulombTangential> sim(normal, tangential, cfg,
                                                                  ch.walls);
  // Loose hexagonal rows (0.05 mm gaps along rows, 0.03 mm between rows) with jitter.
  SplitMix64 rng(7);
  const double dx = 2.05e-3, dy = 1.75e-3;
  const int per_row = static_cast<int>((w - 2 * kR) / dx) - 1;
  const int n = 10000;
  for (int k = 0; k < n; ++k) {
    const int row = k / per_row, col = k % per_row;
    const double x = 1.5 * kR + col * dx + (row % 2 ? 0.5 * dx : 0.0) + rng.uniform(-2e-5, 2e-5);
    const double y = 1.2 * kR + row * dy;
    sim.add_particle(Vec<2>(x, y), Vec<2>::Zero(), kR, m, 0.4 * m * kR * kR, k);
  }
  sim.prime();
  double max_overlap = 0;
  const int steps = static_cast<int>(0.45 / cfg.dt_s);
  // The wall force is averaged over the last 0.05 s: the pile's residual vibration averages out
  // (the momentum change over the window is below 1e-4 of the weight times the window).
  const int averaging_steps = static_cast<int>(0.05 / cfg.dt_s);
  double wall_fy = 0, ke_peak = 0;
  int samples = 0;
  std::vector<double> ke_end;  // kinetic energy over the last 0.05 s
  for (int k = 1; k <= steps; ++k) {
    sim.step();
    if (k % 200 == 0) {
      max_overlap = max_counting_nan(max_overlap, sim.contact_stats().max_overlap_over_radius);
      ke_peak = std::max(ke_peak, sim.kinetic_energy());
    }
    if (k > steps - averaging_steps && k % 50 == 0) {
      for (const auto& f : sim.wall_forces()) wall_fy += f.y();
      ++samples;
      ke_end.push_back(sim.kinetic_energy());
    }
  }
  const auto& p = sim.particles();
  ASSERT_EQ(p.size(), static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < p.size(); ++i) {
    ASSERT_TRUE(p.x[i].x() > 0 && p.x[i].x() < w && p.x[i].y() > 0 && p.x[i].y() < l)
        << "grain " << p.id[i] << " at " << p.x[i].transpose();
  }
  EXPECT_LT(max_overlap, 0.01);
  // At rest: over the last 0.05 s the median kinetic energy is below 1e-4 of its peak during
  // the collapse, and the rms speed below 1% of sqrt(g R) = 0.1 m/s. The median, because rare
  // local rearrangements of a settled pile come and go; which steps they hit depends on
  // rounding (one realisation caught one at the last step with v_rms = 1.9e-3 m/s).
  std::nth_element(ke_end.begin(), ke_end.begin() + static_cast<std::ptrdiff_t>(ke_end.size() / 2),
                   ke_end.end());
  const double ke = ke_end[ke_end.size() / 2];
  const double v_rms = std::sqrt(2 * ke / (n * m));
  EXPECT_LT(ke, 1e-4 * ke_peak) << "KE " << ke << " peak " << ke_peak;
  EXPECT_LT(v_rms, 1e-2 * std::sqrt(kG * kR)) << "v_rms = " << v_rms;
  // Static pile: the walls carry the weight (vertical force balance within 1e-3).
  ASSERT_GT(samples, 0);
  EXPECT_NEAR(-wall_fy / samples / (n * m * kG), 1.0, 1e-3);
}

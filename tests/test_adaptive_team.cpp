// The adaptive thread team (io/adaptive_team.hpp): its choice on synthetic throughputs (no
// timing of this machine), and the engine's results when the team changes size between calls
// of advance() (bit for bit the one-thread run).
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>
#include <numbers>

#include "io/adaptive_team.hpp"
#include "dem/channel.hpp"
#include "dem/rng.hpp"
#include "dem/simulation.hpp"

using namespace granflow;

namespace {

// Feeds the team windows of `window_s` wall seconds for `total_s`, at `rate(threads, t)`
// particle-steps per second; returns the wall seconds spent on each team size.
template <class Rate>
std::pair<double, double> drive(AdaptiveTeam& team, double total_s, Rate rate,
                                double window_s = 0.05) {
  double on_one = 0, on_full = 0;
  for (double t = 0; t < total_s; t += window_s) {
    const int n = team.threads();
    (n == 1 ? on_one : on_full) += window_s;
    team.record(rate(n, t) * window_s, window_s);
  }
  return {on_one, on_full};
}

}  // namespace

TEST(AdaptiveTeam, KeepsTwoThreadsWhenTheyAreFaster) {
  AdaptiveTeam team(2);
  const auto [one, full] = drive(team, 60, [](int n, double) { return n == 2 ? 1.8e8 : 1e8; });
  EXPECT_EQ(team.threads(), 2);
  // Only the probes of one thread: 0.25 s in each 10 s hold.
  EXPECT_LT(one / (one + full), 0.05);
}

TEST(AdaptiveTeam, DropsToOneThreadBesideABusyCoreAndLosesUnderTenPercent) {
  // Measured on this machine: a 2-thread run beside a busy core, 2-8x slower than one thread.
  AdaptiveTeam team(2);
  const double r1 = 1e8, r2 = r1 / 5;
  const auto [one, full] = drive(team, 120, [&](int n, double) { return n == 2 ? r2 : r1; });
  EXPECT_EQ(team.threads(), 1);
  const double work = one * r1 + full * r2;
  EXPECT_GT(work / ((one + full) * r1), 0.9) << "throughput against one thread throughout";
}

TEST(AdaptiveTeam, SwitchesWhenTheOtherCoreBecomesBusyAndBackWhenItIsFree) {
  AdaptiveTeam team(2);
  // Free for 30 s, then busy for 30 s, then free again.
  auto rate = [](int n, double t) {
    const bool busy = t >= 30 && t < 60;
    return n == 1 ? 1e8 : busy ? 2e7 : 1.8e8;
  };
  drive(team, 29, rate);
  EXPECT_EQ(team.threads(), 2);
  AdaptiveTeam later = team;
  // Within a second of the core becoming busy the slowdown is seen and one thread chosen.
  double t = 29;
  for (; t < 31.5; t += 0.05) later.record(rate(later.threads(), t) * 0.05, 0.05);
  EXPECT_EQ(later.threads(), 1);
  // Freed again, the next probe (within one hold, 10 s) finds two threads faster.
  for (; t < 72; t += 0.05) later.record(rate(later.threads(), t) * 0.05, 0.05);
  EXPECT_EQ(later.threads(), 2);
}

TEST(AdaptiveTeam, OneCoreMeansOneThreadAndNoSwitching) {
  AdaptiveTeam team(1);
  drive(team, 30, [](int, double) { return 1e8; });
  EXPECT_EQ(team.threads(), 1);
  EXPECT_EQ(team.switches(), 0);
}

// The engine part of "switching changes no trajectory": a pile of 3000 grains (above the 1024
// at which the parallel loops engage) advanced in chunks whose team alternates between two
// threads and one ends bit for bit where the one-thread run ends.
TEST(AdaptiveTeam, ChangingTheTeamBetweenAdvancesChangesNoBit) {
  constexpr double kR = 1e-3, kRho = 3840, kF = 100;
  const double m = 4.0 / 3.0 * std::numbers::pi * kR * kR * kR * kRho;
  const KuwabaraKonoNormal normal{5e9 / kF, 300 * std::pow(kF, -0.6)};
  const ViscousCoulombTangential tangential{0.3 * std::pow(kF, -0.4), 0.2};
  const Channel<2> ch = build_channel<2>(0.1, 0.2, 0.0, 0.0);
  SimulationConfig<2> cfg;
  cfg.dt_s = normal.contact_time(0.5 * m, 2.0) / 50;
  cfg.gravity_m_s2 = Vec<2>(0, -9.8);
  cfg.skin_m = 2e-4;
  using Sim = Simulation<2, KuwabaraKonoNormal, ViscousCoulombTangential>;
  auto make = [&] {
    Sim sim(normal, tangential, cfg, ch.walls);
    SplitMix64 rng(3);
    const double dx = 2.05e-3, dy = 1.8e-3;
    const int per_row = static_cast<int>((0.1 - 2 * kR) / dx) - 1;
    for (int k = 0; k < 3000; ++k) {
      const int row = k / per_row, col = k % per_row;
      const double x = 1.5 * kR + col * dx + (row % 2 ? 0.5 * dx : 0.0) + rng.uniform(-2e-5, 2e-5);
      sim.add_particle(Vec<2>(x, 1.2 * kR + row * dy), Vec<2>(rng.uniform(-0.1, 0.1), 0), kR, m,
                       0.4 * m * kR * kR, k);
    }
    sim.prime();
    return sim;
  };
  const int max_before = omp_get_max_threads();
  Sim one = make(), mixed = make();
  omp_set_num_threads(1);
  for (int c = 0; c < 40; ++c) one.advance(250);
  for (int c = 0; c < 40; ++c) {
    omp_set_num_threads(c % 3 == 0 ? 1 : 2);
    mixed.advance(250);
  }
  omp_set_num_threads(max_before);
  ASSERT_EQ(one.particles().size(), mixed.particles().size());
  const auto& a = one.particles();
  const auto& b = mixed.particles();
  EXPECT_EQ(std::memcmp(a.x.data(), b.x.data(), a.x.size() * sizeof(a.x[0])), 0);
  EXPECT_EQ(std::memcmp(a.v.data(), b.v.data(), a.v.size() * sizeof(a.v[0])), 0);
  EXPECT_EQ(std::memcmp(a.w.data(), b.w.data(), a.w.size() * sizeof(a.w[0])), 0);
}

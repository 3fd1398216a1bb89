// The 2D per-particle pass in AVX2 (dem/planar_kick_drift.hpp) against the operations it
// states, written out grain by grain with std::fma where it fuses: the same values bit for bit,
// the grains outside the four-grain groups untouched, the largest squared displacement that of
// the grain that moved most. (The engine's states with and without the pass are bit-identical:
// bench/README.md, "The 2D per-particle pass in AVX2".)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "dem/planar_kick_drift.hpp"

#ifdef GRANFLOW_PLANAR_KICK_AVX2
namespace {

using namespace granflow;

struct alignas(32) Entry {
  double v[4];
};

struct State {
  std::vector<Entry> entries;
  std::vector<double> f, tau, inv_mass, inv_inertia, x, v, vp, w, wp, ref;
};

constexpr std::size_t kGrains = 11, kOwn = 3;                // entries of grain i at kOwn + i
constexpr double kG[2] = {0.0, -9.81};                       // m/s^2
constexpr double kH = 3.26e-8, kDt = 6.52e-8, kExtra = 1.0;  // s, s, 2 lambda - 1

State random_state(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), mass(1e-5, 3e-5);
  State s;
  s.entries.resize(kOwn + kGrains);
  for (Entry& e : s.entries)
    for (double& c : e.v) c = unit(rng);
  auto fill = [&](std::vector<double>& a, std::size_t n, double scale) {
    a.resize(n);
    for (double& c : a) c = scale * unit(rng);
  };
  fill(s.f, 2 * kGrains, 1.0);
  fill(s.tau, kGrains, 1.0);
  fill(s.x, 2 * kGrains, 0.05);
  fill(s.v, 2 * kGrains, 2.0);
  fill(s.vp, 2 * kGrains, 1.0);
  fill(s.w, kGrains, 1e3);
  fill(s.wp, kGrains, 1.0);
  s.ref = s.x;
  for (double& c : s.ref) c += 1e-5 * unit(rng);
  for (std::size_t i = 0; i < kGrains; ++i) {
    s.inv_mass.push_back(1.0 / mass(rng));
    s.inv_inertia.push_back(1.0 / (0.4 * mass(rng) * 1e-6));
  }
  return s;
}

PlanarPass pass_of(State& s) {
  return {s.entries.front().v,
          kOwn,
          kG[0],
          kG[1],
          s.f.data(),
          s.tau.data(),
          s.inv_mass.data(),
          s.inv_inertia.data(),
          s.x.data(),
          s.v.data(),
          s.vp.data(),
          s.w.data(),
          s.wp.data(),
          s.ref.data()};
}

// Grain i as the pass's comment says, one operation at a time.
template <bool kDrift>
void reference_grain(State& s, std::size_t i, double& m) {
  double* const e = s.entries[kOwn + i].v;
  for (int c = 0; c < 2; ++c) s.f[2 * i + c] = kG[c] / s.inv_mass[i] + e[c];
  s.tau[i] = 0.0 + e[2];
  for (int c = 0; c < 4; ++c) e[c] = 0.0;
  const double kv = kH * s.inv_mass[i], kw = kH * s.inv_inertia[i];
  if (kDrift) {
    double d[2];
    for (int c = 0; c < 2; ++c) {
      const std::size_t k = 2 * i + c;
      const double dv = kv * s.f[k];
      const double vi = (s.v[k] + dv) + dv;
      const double xi = std::fma(vi, kDt, s.x[k]);
      s.v[k] = vi;
      s.x[k] = xi;
      s.vp[k] = std::fma(dv, kExtra, vi);
      d[c] = xi - s.ref[k];
    }
    const double d2 = std::fma(d[0], d[0], d[1] * d[1]);
    m = m < d2 ? d2 : m;
    const double dw = kw * s.tau[i];
    const double wi = (s.w[i] + dw) + dw;
    s.w[i] = wi;
    s.wp[i] = std::fma(dw, kExtra, wi);
  } else {
    for (int c = 0; c < 2; ++c) s.v[2 * i + c] = std::fma(kv, s.f[2 * i + c], s.v[2 * i + c]);
    s.w[i] = std::fma(kw, s.tau[i], s.w[i]);
  }
}

template <bool kDrift>
void expect_the_stated_operations() {
  State pass_state = random_state(11), expected = pass_state;
  // Grains 1 to 10: two groups of four (1-4, 5-8), grains 9 and 10 left to the caller.
  double m_pass = 1e-30, m_expected = 1e-30;
  const std::size_t done =
      planar_sum_kick_drift<kDrift>(pass_of(pass_state), 1, kGrains, kH, kDt, kExtra, m_pass);
  ASSERT_EQ(done, 9u);
  for (std::size_t i = 1; i < done; ++i) reference_grain<kDrift>(expected, i, m_expected);
  const auto same = [](const std::vector<double>& a, const std::vector<double>& b,
                       const char* what) {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k], b[k]) << what << "[" << k << "]";
  };
  same(pass_state.f, expected.f, "f");
  same(pass_state.tau, expected.tau, "tau");
  same(pass_state.x, expected.x, "x");
  same(pass_state.v, expected.v, "v");
  same(pass_state.vp, expected.vp, "vp");
  same(pass_state.w, expected.w, "w");
  same(pass_state.wp, expected.wp, "wp");
  for (std::size_t k = 0; k < pass_state.entries.size(); ++k)
    for (int c = 0; c < 4; ++c)
      EXPECT_EQ(pass_state.entries[k].v[c], expected.entries[k].v[c]) << "entry " << k;
  if (kDrift) {
    // Displacements of up to about 1e-5 m: far above the starting 1e-30, and the largest exactly.
    EXPECT_GT(m_expected, 1e-12);
    EXPECT_EQ(m_pass, m_expected);
  } else {
    EXPECT_EQ(m_pass, 1e-30);
  }
}

TEST(PlanarKickDrift, GivesTheStatedOperationsBitForBit) {
  expect_the_stated_operations<true>();
  expect_the_stated_operations<false>();
}

// The largest displacement must come from the grains' own x^2 + y^2, not from the vector's odd
// lanes (y^2 + x^2 fused the other way) nor from a grain outside the groups.
TEST(PlanarKickDrift, TakesTheLargestDisplacementOfTheGroupsOnly) {
  State s = random_state(5);
  for (std::size_t k = 0; k < s.ref.size(); ++k) s.ref[k] = s.x[k];
  s.ref[2 * 6 + 1] -= 3e-4;  // grain 6 (second group) displaced 3e-4 m in y before the step
  s.ref[2 * 10] -= 1e-2;     // grain 10 is past the groups: the caller's
  double m = 0.0;
  ASSERT_EQ(planar_sum_kick_drift<true>(pass_of(s), 1, kGrains, kH, kDt, kExtra, m), 9u);
  const double dx = s.x[2 * 6] - s.ref[2 * 6], dy = s.x[2 * 6 + 1] - s.ref[2 * 6 + 1];
  EXPECT_EQ(m, std::fma(dx, dx, dy * dy));
  EXPECT_NEAR(std::sqrt(m), 3e-4, 1e-6);  // m: the step moves a grain by about 1e-7 m
}

}  // namespace
#endif

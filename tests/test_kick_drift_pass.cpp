// The per-particle passes in AVX2 (dem/planar_kick_drift.hpp in 2D, dem/spatial_kick_drift.hpp
// in 3D) against the operations they state, written out grain by grain with std::fma where they
// fuse: the same values bit for bit, the grains outside the four-grain groups untouched, the
// largest squared displacement that of the grain that moved most. (The engine's states with and
// without the passes are bit-identical: bench/README.md, "The 2D per-particle pass in AVX2" and
// "The 3D per-particle pass in AVX2".)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "dem/planar_kick_drift.hpp"
#include "dem/spatial_kick_drift.hpp"

#ifdef GRANFLOW_KICK_PASS_AVX2
namespace {

using namespace granflow;

// D: dimension; S: spin components; A: doubles per entry (force, torque, 2D padding).
template <int Dim>
struct Layout {
  static constexpr int D = Dim, S = Dim == 2 ? 1 : 3, A = Dim == 2 ? 4 : 6;
  // The pass in the form asked for: with or without the drift, from one entry or two.
  static std::size_t pass(const KickDriftPass& p, std::size_t i0, std::size_t i1, double h,
                          double dt, double extra, double& m, bool drift, bool two) {
    const auto run = [&]<bool kDrift, bool kTwo>() {
      if constexpr (Dim == 2)
        return planar_sum_kick_drift<kDrift, kTwo>(p, i0, i1, h, dt, extra, m);
      else
        return spatial_sum_kick_drift<kDrift, kTwo>(p, i0, i1, h, dt, extra, m);
    };
    if (drift)
      return two ? run.template operator()<true, true>() : run.template operator()<true, false>();
    return two ? run.template operator()<false, true>() : run.template operator()<false, false>();
  }
};

// The entries' storage is 32-byte aligned, as the engine's 2D buffer is (the 2D pass loads and
// stores whole entries as aligned vectors).
struct alignas(32) Block {
  double v[4];
};

struct State {
  std::vector<Block> storage;
  std::vector<double> f, tau, inv_mass, inv_inertia, x, v, vp, w, wp, ref;
  double* entries() { return storage.front().v; }
  std::vector<double> entry_values() const {
    std::vector<double> all;
    for (const Block& b : storage) all.insert(all.end(), b.v, b.v + 4);
    return all;
  }
};

// Grain i's entries at kOwn + i and, in the two-entry form, first at kPrevious + i.
constexpr std::size_t kGrains = 11, kOwn = 3, kPrevious = kOwn + kGrains;
constexpr double kG[3] = {0.3, -9.81, 0.7};                  // m/s^2 (a tilted gravity)
constexpr double kH = 3.26e-8, kDt = 6.52e-8, kExtra = 1.0;  // s, s, 2 lambda - 1

template <class L>
State random_state(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), mass(1e-5, 3e-5);
  State s;
  auto fill = [&](std::vector<double>& a, std::size_t n, double scale) {
    a.resize(n);
    for (double& c : a) c = scale * unit(rng);
  };
  s.storage.resize((L::A * (kPrevious + kGrains) + 3) / 4);
  for (Block& b : s.storage)
    for (double& c : b.v) c = unit(rng);
  fill(s.f, L::D * kGrains, 1.0);
  fill(s.tau, L::S * kGrains, 1.0);
  fill(s.x, L::D * kGrains, 0.05);
  fill(s.v, L::D * kGrains, 2.0);
  fill(s.vp, L::D * kGrains, 1.0);
  fill(s.w, L::S * kGrains, 1e3);
  fill(s.wp, L::S * kGrains, 1.0);
  s.ref = s.x;
  for (double& c : s.ref) c += 1e-5 * unit(rng);
  for (std::size_t i = 0; i < kGrains; ++i) {
    s.inv_mass.push_back(1.0 / mass(rng));
    s.inv_inertia.push_back(1.0 / (0.4 * mass(rng) * 1e-6));
  }
  return s;
}

KickDriftPass pass_of(State& s) {
  return {s.entries(), kOwn,         kPrevious,         {kG[0], kG[1], kG[2]},
          s.f.data(),  s.tau.data(), s.inv_mass.data(), s.inv_inertia.data(),
          s.x.data(),  s.v.data(),   s.vp.data(),       s.w.data(),
          s.wp.data(), s.ref.data()};
}

// Grain i as the pass's comment says, one operation at a time. The squared displacement:
// fma(x, x, y y) in 2D, then fma(z, z, that) in 3D.
template <class L>
void reference_grain(State& s, std::size_t i, double& m, bool drift, bool two) {
  constexpr int D = L::D, S = L::S;
  for (int c = 0; c < D; ++c) s.f[D * i + c] = kG[c] / s.inv_mass[i];
  for (int c = 0; c < S; ++c) s.tau[S * i + c] = 0.0;
  for (const std::size_t first : {kPrevious, kOwn}) {
    if (first == kPrevious && !two) continue;
    double* const e = s.entries() + L::A * (first + i);
    for (int c = 0; c < D; ++c) s.f[D * i + c] += e[c];
    for (int c = 0; c < S; ++c) s.tau[S * i + c] += e[D + c];
    for (int c = 0; c < L::A; ++c) e[c] = 0.0;
  }
  const double kv = kH * s.inv_mass[i], kw = kH * s.inv_inertia[i];
  if (drift) {
    double d[3] = {0, 0, 0};
    for (int c = 0; c < D; ++c) {
      const std::size_t k = D * i + c;
      const double dv = kv * s.f[k];
      const double vi = (s.v[k] + dv) + dv;
      const double xi = std::fma(vi, kDt, s.x[k]);
      s.v[k] = vi;
      s.x[k] = xi;
      s.vp[k] = std::fma(dv, kExtra, vi);
      d[c] = xi - s.ref[k];
    }
    double d2 = std::fma(d[0], d[0], d[1] * d[1]);
    if (D == 3) d2 = std::fma(d[2], d[2], d2);
    m = m < d2 ? d2 : m;
    for (int c = 0; c < S; ++c) {
      const std::size_t k = S * i + c;
      const double dw = kw * s.tau[k];
      const double wi = (s.w[k] + dw) + dw;
      s.w[k] = wi;
      s.wp[k] = std::fma(dw, kExtra, wi);
    }
  } else {
    for (int c = 0; c < D; ++c) s.v[D * i + c] = std::fma(kv, s.f[D * i + c], s.v[D * i + c]);
    for (int c = 0; c < S; ++c) s.w[S * i + c] = std::fma(kw, s.tau[S * i + c], s.w[S * i + c]);
  }
}

template <class L>
class KickDriftPassTest : public ::testing::Test {};
using Layouts = ::testing::Types<Layout<2>, Layout<3>>;
TYPED_TEST_SUITE(KickDriftPassTest, Layouts);

template <class L>
void expect_the_stated_operations(bool drift, bool two) {
  State pass_state = random_state<L>(11), expected = pass_state;
  // Grains 1 to 10: two groups of four (1-4, 5-8), grains 9 and 10 left to the caller.
  double m_pass = 1e-30, m_expected = 1e-30;
  const std::size_t done =
      L::pass(pass_of(pass_state), 1, kGrains, kH, kDt, kExtra, m_pass, drift, two);
  ASSERT_EQ(done, 9u);
  for (std::size_t i = 1; i < done; ++i) reference_grain<L>(expected, i, m_expected, drift, two);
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
  same(pass_state.entry_values(), expected.entry_values(), "entries");
  if (drift) {
    // Displacements of up to about 1e-5 m: far above the starting 1e-30, and the largest exactly.
    EXPECT_GT(m_expected, 1e-12);
    EXPECT_EQ(m_pass, m_expected);
  } else {
    EXPECT_EQ(m_pass, 1e-30);
  }
}

TYPED_TEST(KickDriftPassTest, GivesTheStatedOperationsBitForBit) {
  for (const bool two : {false, true}) {
    SCOPED_TRACE(two ? "two entries" : "one entry");
    expect_the_stated_operations<TypeParam>(true, two);
    expect_the_stated_operations<TypeParam>(false, two);
  }
}

// The largest displacement must be a grain's own sum of squares, fused as stated (in 2D not the
// vector's odd lanes, y^2 + x^2 fused the other way; in 3D not a mix of two grains' components),
// for each grain of the groups in turn, and never that of a grain outside the groups. The moved
// grain's components are of one size, so that fusing in another order shows in the last bit of
// some of the 200 trials.
TYPED_TEST(KickDriftPassTest, TakesTheLargestDisplacementOfEachGrainOfTheGroupsOnly) {
  using L = TypeParam;
  constexpr int D = L::D;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> component(1e-4, 3e-4);  // m
  for (std::uint64_t trial = 0; trial < 200; ++trial) {
    State s = random_state<L>(trial);
    s.ref = s.x;
    const std::size_t moved = 1 + trial % 8;
    for (int c = 0; c < D; ++c) s.ref[D * moved + c] -= component(rng);
    s.ref[D * 10] -= 1e-2;  // grain 10 is past the groups: the caller's
    double m = 0.0;
    ASSERT_EQ(L::pass(pass_of(s), 1, kGrains, kH, kDt, kExtra, m, true, false), 9u);
    double d[3] = {0, 0, 0};
    for (int c = 0; c < D; ++c) d[c] = s.x[D * moved + c] - s.ref[D * moved + c];
    double d2 = std::fma(d[0], d[0], d[1] * d[1]);
    if (D == 3) d2 = std::fma(d[2], d[2], d2);
    ASSERT_EQ(m, d2) << "trial " << trial << ", grain " << moved;
  }
}

}  // namespace
#endif

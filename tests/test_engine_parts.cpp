// The parts the simulation coordinates, each on its own: the contact kernel against the laws'
// formulas, the spring store across a list rebuild, Gear's integrator against the harmonic
// oscillator's exact solution, and the thread plan outside a parallel region.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <type_traits>

#include "dem/contact_history.hpp"
#include "dem/contact_kernel.hpp"
#include "dem/gear_integrator.hpp"
#include "dem/simulation.hpp"
#include "dem/thread_plan.hpp"

using namespace granflow;

namespace {
constexpr double kR = 1e-3;                                                  // m
constexpr double kM = 4.0 / 3.0 * std::numbers::pi * kR * kR * kR * 3840.0;  // kg
constexpr double kI = 0.4 * kM * kR * kR;                                    // kg m^2
const KuwabaraKonoNormal kNormal{5e9, 300};  // the paper's law (N m^-3/2, N s m^-3/2)

template <int D>
Vec<D> axis_x() {
  Vec<D> e = Vec<D>::Zero();
  e[0] = 1;
  return e;
}
}  // namespace

// Two grains overlapping by xi and approaching at u along the line of centres: the kernel's pair
// force is the normal law's F(xi, xi_dot = u) along that line, on both paths (the 2D scalar
// kernel and the 3D vector one), with no tangential force when nothing slides.
template <int D>
void pair_force_is_the_normal_law() {
  const double xi = 2e-6, u = 0.3;  // m, m/s
  Particles<D> p;
  p.add(Vec<D>::Zero(), u * axis_x<D>(), kR, kM, kI, 0);
  p.add((2 * kR - xi) * axis_x<D>(), Vec<D>::Zero(), kR, kM, kI, 1);
  const std::vector<Vec<D>> vp = p.v;
  const std::vector<Spin<D>> wp = p.w;
  const NeighbourList<D> nl;
  const std::vector<Wall<D>> walls;
  const ContactKernel<D, KuwabaraKonoNormal, ViscousCoulombTangential> kernel(
      kNormal, ViscousCoulombTangential{0.3, 0.2}, 1e-7);
  const ContactInputs<D> in(p, vp.data(), wp.data(), nl, walls);
  const auto c = kernel.pair(in, 1, 0, nullptr);  // on grain 1, pushed along +x
  ASSERT_TRUE(c.touching);
  const double expected = kNormal.force(xi, u);
  EXPECT_NEAR(c.force[0], expected, 1e-12 * expected);
  for (int a = 1; a < D; ++a) EXPECT_EQ(c.force[a], 0.0);
  p.x[1] = (2 * kR + 1e-9) * axis_x<D>();  // just apart
  const auto apart =
      kernel.pair(ContactInputs<D>(p, vp.data(), wp.data(), nl, walls), 1, 0, nullptr);
  EXPECT_FALSE(apart.touching);
  EXPECT_EQ(apart.force.squaredNorm(), 0.0);
}

TEST(EngineParts, PairForceIsTheNormalLawAlongTheLineOfCentres2D) {
  pair_force_is_the_normal_law<2>();
}
TEST(EngineParts, PairForceIsTheNormalLawAlongTheLineOfCentres3D) {
  pair_force_is_the_normal_law<3>();
}

// A grain pressed into a floor by xi at speed u: the wall is a body of infinite mass and radius,
// so the force is the law's F(xi, u) along the floor's normal.
TEST(EngineParts, WallContactIsTheLawWithARigidBody) {
  const double xi = 3e-6, u = 0.2;
  Particles<3> p;
  p.add(Vec<3>(0, 0, kR - xi), Vec<3>(0, 0, -u), kR, kM, kI, 0);
  const std::vector<Wall<3>> walls{
      Wall<3>(Vec<3>(-1, -1, 0), {Vec<3>(2, 0, 0), Vec<3>(0, 2, 0)}, "floor")};
  NeighbourList<3> nl(2e-4);
  nl.build(p, walls, false);
  ASSERT_EQ(nl.wall_entry.size(), 1u);
  const std::vector<Vec<3>> vp = p.v;
  const std::vector<Spin<3>> wp = p.w;
  const ContactKernel<3, KuwabaraKonoNormal, NoTangential> kernel(kNormal, NoTangential{}, 1e-7);
  const ContactHistory<3, false> none;
  const auto c = kernel.wall(ContactInputs<3>(p, vp.data(), wp.data(), nl, walls), none, 0, 0);
  const double expected = kNormal.force(xi, u);
  EXPECT_NEAR(c.force.z(), expected, 1e-12 * expected);
  EXPECT_EQ(c.force.x(), 0.0);
  EXPECT_EQ(c.force.y(), 0.0);
}

// Springs are keyed by the grains' ids: after a rebuild that re-orders the grains (and may swap
// which grain of a pair comes first), every pair finds its spring, seen from its new first grain.
TEST(EngineParts, SpringsFollowTheirGrainsThroughARebuild) {
  Particles<2> p;
  // A row of touching grains, added in reverse order, so the build's cell order re-orders them.
  const int n = 6;
  for (int k = 0; k < n; ++k)
    p.add(Vec<2>((n - 1 - k) * 1.9 * kR, 0.0), Vec<2>::Zero(), kR, kM, kI, 100 + k);
  const std::vector<Wall<2>> walls;
  NeighbourList<2> nl(2e-4);
  nl.build(p, walls, false);
  ContactHistory<2, true> springs;
  springs.restore({}, nl, p.id);  // sized for the lists, all unstretched
  ASSERT_EQ(nl.first.size(), static_cast<std::size_t>(n - 1));
  // Spring of each pair: (id of its first grain, id of its second grain) in metres, as a vector.
  const auto code = [](std::int64_t a, std::int64_t b) { return Vec<2>(1e-9 * a, 1e-9 * b); };
  for (std::size_t q = 0; q < nl.first.size(); ++q)
    springs.pair(q) = code(p.id[nl.first[q]], p.id[nl.second[q]]);
  const auto saved = springs.save(nl);
  const std::vector<std::int64_t> ids_before = p.id;
  nl.build(p, walls, true);
  ASSERT_NE(p.id, ids_before) << "the test needs a re-ordering build";
  springs.restore(saved, nl, p.id);
  for (std::size_t q = 0; q < nl.first.size(); ++q) {
    const std::int64_t a = p.id[nl.first[q]], b = p.id[nl.second[q]];
    // Seen from (a, b) as written, or written from (b, a) and now seen from a: its negative.
    const Vec<2> s = springs.pair(q);
    const bool same_order = s.isApprox(code(a, b));
    const bool flipped = s.isApprox(-code(b, a));
    EXPECT_TRUE(same_order || flipped) << "pair " << a << "-" << b << " got " << s.transpose();
  }
}

// A law without history gets a store with nothing in it.
TEST(EngineParts, ALawWithoutHistoryCarriesNoSprings) {
  EXPECT_TRUE((std::is_empty_v<ContactHistory<2, false>>));
  EXPECT_TRUE((std::is_empty_v<ContactHistory<3, false>>));
  EXPECT_LT(sizeof(Simulation<2, KuwabaraKonoNormal, ViscousCoulombTangential>),
            sizeof(Simulation<2, KuwabaraKonoNormal, CundallStrackTangential>));
}

// Gear's predictor-corrector on x'' = -omega^2 x, driven directly: over one period the error
// against cos(omega t) falls at least 2^4 per halving of dt (the 6-value scheme's global order
// for second-order equations is at least 4; Allen & Tildesley 1987, app. E).
namespace {
double gear_oscillator_error(int steps_per_period) {
  const double k = 1e3;  // N/m
  const double omega = std::sqrt(k / kM), period = 2 * std::numbers::pi / omega;
  const double dt = period / steps_per_period, x0 = 1e-4;
  Particles<2> p;
  p.add(Vec<2>(x0, 0), Vec<2>::Zero(), kR, kM, kI, 0);
  p.f[0] = -k * p.x[0];
  GearIntegrator<2> gear;
  gear.start(p, dt);
  std::vector<Vec<2>> vp(1);
  std::vector<Spin<2>> wp(1);
  double unused = 0;
  for (int s = 0; s < steps_per_period; ++s) {
    gear.predict<false>(p, vp.data(), wp.data(), dt, nullptr, false, unused);
    const Vec<2> f = -k * p.x[0];
    gear.correct(p, dt, [&](std::size_t, Vec<2>& fi, Spin<2>& ti) {
      fi = f;
      ti = 0.0;
    });
  }
  return std::abs(p.x[0].x() - x0) / x0;  // cos(omega T) = 1
}
}  // namespace

TEST(EngineParts, GearIntegratorConvergesAtFourthOrderOrBetter) {
  const double coarse = gear_oscillator_error(100), fine = gear_oscillator_error(200);
  EXPECT_LT(coarse, 1e-4);
  EXPECT_GT(coarse / fine, 16.0) << "errors " << coarse << " and " << fine;
}

// Outside a parallel region the plan is a team of one: its slot is the largest displacement and
// its run is every block.
TEST(EngineParts, ThreadPlanOutsideAParallelRegionIsOneThreadWithEveryBlock) {
  ThreadPlan plan;
  plan.reset(false);
  EXPECT_EQ(plan.planned_threads(), 1);
  plan.displacement_slot() = 2.5e-9;
  EXPECT_EQ(plan.largest_displacement2(), 2.5e-9);
  EXPECT_FALSE(plan.timed());
  Particles<2> p;
  for (int k = 0; k < 700; ++k)
    p.add(Vec<2>((k % 30) * 2.1 * kR, (k / 30) * 2.1 * kR), Vec<2>::Zero(), kR, kM, kI, k);
  NeighbourList<2> nl(5e-4);
  nl.build(p, {}, true);
  ForceBlocks blocks;
  blocks.build(p.size(), nl.first, nl.second, nl.wall_begin);
  plan.plan(blocks);
  const auto [b0, b1] = ThreadPlan::my_blocks(blocks);
  EXPECT_EQ(b0, 0u);
  EXPECT_EQ(b1, blocks.blocks());
}

// The paper's law in 2D has a kernel of its own (ContactKernel::planar_block on
// planar_pair_force for pairs, planar_viscous_force for walls); the 3D engine evaluates the same
// law through its own (spatial_pair_force, checked against the vector law in
// test_spatial_kernel.cpp, for pairs; the generic vector path for walls). Grains in the plane
// z = 0 spinning about z are the same physical system, so every force and torque must agree to
// rounding: an independent check of the 2D kernel's algebra (1/r as r/r^2, speeds from d, the
// clamp for the cap, torque signs).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <string>

#include "dem/simulation.hpp"
#include "io/cpu_features.hpp"
#include "tests/max_counting_nan.hpp"

using granflow::test_util::max_counting_nan;

using namespace granflow;

namespace {

constexpr double kRadius = 1e-3;  // m, the paper's grain
constexpr double kMass = 4.0 / 3.0 * std::numbers::pi * kRadius * kRadius * kRadius * 3840.0;
constexpr double kInertia = 0.4 * kMass * kRadius * kRadius;

struct Grain {
  double x, y, vx, vy, w, r;
};

// A jittered square lattice slightly tighter than the grains: overlaps from zero to about
// 1e-5 m (twice the largest of a 4 m/s impact at the paper's stiffness), pairs apart, fast
// separating contacts (the normal force clamped at zero), and a 0.2% spread of radii. Half the
// grains move fast (sliding contacts), half slowly (sticking ones).
std::vector<Grain> jittered_lattice(int side, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-2.5e-6, 2.5e-6), unit(-1.0, 1.0),
      radius(0.999 * kRadius, 1.001 * kRadius);
  std::bernoulli_distribution fast(0.5);
  std::vector<Grain> g;
  for (int a = 0; a < side; ++a)
    for (int b = 0; b < side; ++b) {
      const double speed = fast(rng) ? 0.5 : 1e-3;  // m/s
      g.push_back({a * 1.9975e-3 + jitter(rng), b * 1.9975e-3 + jitter(rng), speed * unit(rng),
                   speed * unit(rng), 1e3 * speed * unit(rng), radius(rng)});
    }
  return g;
}

// Dimers: pairs of grains pressed together (overlap 0 to 1e-5 m, any orientation), each pair
// 5 mm from the next, so that a grain has one listed neighbour: loose blocks, half a contact
// per grain, as in the paper's dilute flow.
std::vector<Grain> jittered_dimers(int side, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi), overlap(0.0, 1e-5),
      unit(-1.0, 1.0);
  std::bernoulli_distribution fast(0.5);
  std::vector<Grain> g;
  for (int a = 0; a < side; ++a)
    for (int b = 0; b < side; ++b) {
      const double phi = angle(rng), half = kRadius - 0.5 * overlap(rng);
      for (const double sign : {1.0, -1.0}) {
        const double speed = fast(rng) ? 0.5 : 1e-3;  // m/s
        g.push_back({a * 5e-3 + sign * half * std::cos(phi), b * 5e-3 + sign * half * std::sin(phi),
                     speed * unit(rng), speed * unit(rng), 1e3 * speed * unit(rng), kRadius});
      }
    }
  return g;
}

template <int D>
using PaperLawSim = Simulation<D, KuwabaraKonoNormal, ViscousCoulombTangential>;

// A floor under the lattice's first row and walls beside its first and last columns, pressed
// 3 um into them (a segment in 2D, a wide rectangle through z = 0 in 3D).
template <int D>
std::vector<Wall<D>> box_walls(int side) {
  const double lo = -kRadius + 3e-6, hi = (side - 1) * 1.9975e-3 + kRadius - 3e-6;
  std::vector<Wall<D>> walls;
  auto add = [&](double x0, double y0, double ex, double ey, const char* name) {
    std::array<Vec<D>, D - 1> e;
    Vec<D> o = Vec<D>::Zero();
    o[0] = x0;
    o[1] = y0;
    e[0] = Vec<D>::Zero();
    e[0][0] = ex;
    e[0][1] = ey;
    if constexpr (D == 3) {
      o[2] = -1.0;
      e[1] = Vec<3>(0.0, 0.0, 2.0);
    }
    walls.emplace_back(o, e, name);
  };
  add(lo - 0.01, lo, hi - lo + 0.02, 0.0, "floor");
  add(lo, lo - 0.01, 0.0, hi - lo + 0.02, "left");
  add(hi, lo - 0.01, 0.0, hi - lo + 0.02, "right");
  return walls;
}

template <int D>
PaperLawSim<D> primed(const std::vector<Grain>& grains, int side) {
  SimulationConfig<D> cfg;
  cfg.dt_s = 1e-8;
  // The paper's constants (Sec. 3): k_n = 5e9 N m^-3/2, kappa_n = 300, kappa_t = 0.3, mu = 0.2.
  PaperLawSim<D> sim(KuwabaraKonoNormal{5e9, 300.0}, ViscousCoulombTangential{0.3, 0.2}, cfg,
                     box_walls<D>(side));
  for (std::size_t k = 0; k < grains.size(); ++k) {
    const Grain& c = grains[k];
    Vec<D> x = Vec<D>::Zero(), v = Vec<D>::Zero();
    x[0] = c.x;
    x[1] = c.y;
    v[0] = c.vx;
    v[1] = c.vy;
    sim.add_particle(x, v, c.r, kMass, kInertia, static_cast<std::int64_t>(k));
    if constexpr (D == 2)
      sim.particles().w.back() = c.w;
    else
      sim.particles().w.back() = Vec<3>(0.0, 0.0, c.w);
  }
  sim.prime();
  return sim;
}

struct Agreement {
  double f_scale = 0, t_scale = 0, f_err = 0, t_err = 0;
  ContactStats two, three;
};

// Forces and torques of the same grains in the 2D and the 3D engine, after prime().
Agreement compare_engines(const std::vector<Grain>& grains, int side) {
  PaperLawSim<2> two = primed<2>(grains, side);
  PaperLawSim<3> three = primed<3>(grains, side);
  const auto& p2 = two.particles();
  const auto& p3 = three.particles();
  EXPECT_EQ(p2.size(), p3.size());
  std::map<std::int64_t, std::size_t> at3;
  for (std::size_t k = 0; k < p3.size(); ++k) at3[p3.id[k]] = k;
  Agreement a;
  for (std::size_t k = 0; k < p2.size(); ++k) {
    const std::size_t m = at3.at(p2.id[k]);
    a.f_scale = std::max(a.f_scale, p2.f[k].norm());
    a.t_scale = std::max(a.t_scale, std::abs(p2.tau[k]));
    a.f_err =
        max_counting_nan(a.f_err, std::hypot(p2.f[k].x() - p3.f[m].x(), p2.f[k].y() - p3.f[m].y()));
    a.t_err = max_counting_nan(a.t_err, std::abs(p2.tau[k] - p3.tau[m].z()));
    EXPECT_EQ(p3.f[m].z(), 0.0);
  }
  a.two = two.contact_stats();
  a.three = three.contact_stats();
  EXPECT_EQ(a.two.particle_contacts, a.three.particle_contacts);
  EXPECT_EQ(a.two.wall_contacts, a.three.wall_contacts);
  return a;
}

}  // namespace

// The packed lattice: blocks of several chunks, rows cut between two.
TEST(PlanarKernel, MatchesTheThreeDimensionalPathToRounding) {
  const int side = 30;
  const Agreement a = compare_engines(jittered_lattice(side, 7), side);
  // Enough contacts of each kind for the comparison to mean something.
  EXPECT_GT(a.two.particle_contacts, 600u);
  EXPECT_GT(a.two.wall_contacts, 40u);
  EXPECT_GT(a.f_scale, 1e-1);  // N: overlaps of up to 1e-5 m
  EXPECT_GT(a.t_scale, 1e-6);  // N m
  // Rounding only: a few ulps of the largest force, summed over a grain's contacts.
  EXPECT_LT(a.f_err, 1e-12 * a.f_scale) << a.f_err << " N of " << a.f_scale;
  EXPECT_LT(a.t_err, 1e-12 * a.t_scale) << a.t_err << " N m of " << a.t_scale;
}

// The dimers: loose blocks.
TEST(PlanarKernel, LooseBlocksMatchTheThreeDimensionalPath) {
  const int side = 30;
  const Agreement a = compare_engines(jittered_dimers(side, 11), side);
  // Half a contact per grain (below the chunks' one per row), nearly every dimer touching.
  EXPECT_GT(a.two.particle_contacts, 850u);
  EXPECT_LE(a.two.particle_contacts, 900u);
  EXPECT_GT(a.f_scale, 1e-1);
  EXPECT_GT(a.t_scale, 1e-6);
  EXPECT_LT(a.f_err, 1e-12 * a.f_scale) << a.f_err << " N of " << a.f_scale;
  EXPECT_LT(a.t_err, 1e-12 * a.t_scale) << a.t_err << " N m of " << a.t_scale;
}

// The pair forces' AVX-512 form (where the CPU runs it) and the build's AVX2 form are one loop
// compiled twice: the same operations lane by lane, so 200 steps of the packed lattice must
// give bit-identical states, in the 2D kernel and the 3D one. GRANFLOW_AVX512=0 chooses AVX2
// when a kernel is made.
template <int D>
void expect_same_steps_in_avx2_and_avx512() {
  const int side = 30;
  const std::vector<Grain> grains = jittered_lattice(side, 5);
  ASSERT_EQ(setenv(kAvx512Variable, "0", 1), 0);
  PaperLawSim<D> narrow = primed<D>(grains, side);
  ASSERT_EQ(unsetenv(kAvx512Variable), 0);
  PaperLawSim<D> wide = primed<D>(grains, side);
  const bool wide_runs_avx512 = kPairForcesHaveAvx512Form && avx512_allowed();
  EXPECT_STRNE(narrow.kernel().pair_vectors(), "AVX-512");
  EXPECT_EQ(std::string(wide.kernel().pair_vectors()) == "AVX-512", wide_runs_avx512);
  narrow.advance(200);
  wide.advance(200);
  const auto& a = narrow.particles();
  const auto& b = wide.particles();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(narrow.contact_stats().particle_contacts, 600u);
  std::size_t differ = 0;
  for (std::size_t k = 0; k < a.size(); ++k)
    differ += a.x[k] != b.x[k] || a.v[k] != b.v[k] || a.w[k] != b.w[k] || a.f[k] != b.f[k];
  EXPECT_EQ(differ, 0u) << "grains whose state differs between the two paths, D = " << D;
}

TEST(PlanarKernel, AvxTwoAndAvx512GiveBitIdenticalSteps) {
  expect_same_steps_in_avx2_and_avx512<2>();
  expect_same_steps_in_avx2_and_avx512<3>();
}

// A torque's size: a number in 2D, a vector in 3D.
double magnitude(double t) {
  return std::abs(t);
}
double magnitude(const Vec<3>& t) {
  return t.norm();
}

// A scene whose grains all have one radius takes the paper kernel's equal-radii path (the radii
// not loaded, and in 2D not stored); one more grain of another radius, far from the rest and at
// rest, sends the same grains through the general path. The same operations on the same
// values, so forces and torques agree to rounding (the blocks' bounds, and with them the order
// of a few sums, may move with the extra grain), and so do the states 200 steps later.
template <int D>
void expect_equal_radii_path_to_give_the_general_paths_values() {
  const int side = 30;
  std::vector<Grain> grains = jittered_lattice(side, 3);
  for (Grain& g : grains) g.r = kRadius;
  std::vector<Grain> with_odd = grains;
  with_odd.push_back({0.5, 0.5, 0.0, 0.0, 0.0, 0.5 * kRadius});
  PaperLawSim<D> equal = primed<D>(grains, side);
  PaperLawSim<D> general = primed<D>(with_odd, side);
  EXPECT_EQ(equal.common_radius(), kRadius);
  EXPECT_EQ(general.common_radius(), 0.0);
  EXPECT_GT(equal.contact_stats().particle_contacts, 600u);
  EXPECT_EQ(equal.contact_stats().particle_contacts, general.contact_stats().particle_contacts);
  const auto compare = [&](const char* when, double x_tol_m) {
    const auto& a = equal.particles();
    const auto& b = general.particles();
    ASSERT_EQ(a.size() + 1, b.size());
    std::map<std::int64_t, std::size_t> at;
    for (std::size_t k = 0; k < b.size(); ++k) at[b.id[k]] = k;
    double f_scale = 0, t_scale = 0, f_err = 0, t_err = 0, x_err = 0;
    for (std::size_t k = 0; k < a.size(); ++k) {
      const std::size_t m = at.at(a.id[k]);
      f_scale = std::max(f_scale, a.f[k].norm());
      t_scale = std::max(t_scale, magnitude(a.tau[k]));
      f_err = max_counting_nan(f_err, (a.f[k] - b.f[m]).norm());
      t_err = max_counting_nan(t_err, magnitude(a.tau[k] - b.tau[m]));
      x_err = max_counting_nan(x_err, (a.x[k] - b.x[m]).norm());
    }
    EXPECT_GT(f_scale, 1e-1) << when << ", D = " << D;  // N: overlaps of up to 1e-5 m
    EXPECT_GT(t_scale, 1e-6) << when << ", D = " << D;  // N m
    EXPECT_LT(f_err, 1e-12 * f_scale)
        << when << ", D = " << D << ": " << f_err << " N of " << f_scale;
    EXPECT_LT(t_err, 1e-12 * t_scale)
        << when << ", D = " << D << ": " << t_err << " N m of " << t_scale;
    EXPECT_LE(x_err, x_tol_m) << when << ", D = " << D;
  };
  compare("after prime()", 0.0);
  equal.advance(200);
  general.advance(200);
  // 200 steps of 1e-8 s at up to 0.5 m/s move a grain 1e-6 m; rounding differences in its
  // forces move it by far less than 1e-15 m.
  compare("after 200 steps", 1e-15);
}

TEST(PlanarKernel, EqualRadiiPathGivesTheGeneralPathsValues) {
  expect_equal_radii_path_to_give_the_general_paths_values<2>();
  expect_equal_radii_path_to_give_the_general_paths_values<3>();
}

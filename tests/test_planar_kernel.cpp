// The paper's law in 2D has a scalar kernel of its own (ContactKernel::planar_viscous_force, for
// pairs and walls); the 3D engine evaluates the same law through its own (spatial_viscous_row,
// checked against the vector law in test_spatial_kernel.cpp, for pairs; the generic vector path
// for walls). Grains in the plane z = 0 spinning about z are the same physical system, so every
// force and torque must agree to rounding: an independent check of the 2D kernel's algebra (1/r
// as r/r^2, speeds from d, the clamp for the cap, torque signs).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <random>

#include "dem/simulation.hpp"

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

}  // namespace

TEST(PlanarKernel, MatchesTheThreeDimensionalPathToRounding) {
  const int side = 30;
  const std::vector<Grain> grains = jittered_lattice(side, 7);
  PaperLawSim<2> two = primed<2>(grains, side);
  PaperLawSim<3> three = primed<3>(grains, side);
  const auto& p2 = two.particles();
  const auto& p3 = three.particles();
  ASSERT_EQ(p2.size(), p3.size());
  std::map<std::int64_t, std::size_t> at3;
  for (std::size_t k = 0; k < p3.size(); ++k) at3[p3.id[k]] = k;

  double f_scale = 0, t_scale = 0, f_err = 0, t_err = 0;
  for (std::size_t k = 0; k < p2.size(); ++k) {
    const std::size_t m = at3.at(p2.id[k]);
    f_scale = std::max(f_scale, p2.f[k].norm());
    t_scale = std::max(t_scale, std::abs(p2.tau[k]));
    f_err = std::max(f_err, std::hypot(p2.f[k].x() - p3.f[m].x(), p2.f[k].y() - p3.f[m].y()));
    t_err = std::max(t_err, std::abs(p2.tau[k] - p3.tau[m].z()));
    EXPECT_EQ(p3.f[m].z(), 0.0);
  }
  // Enough contacts of each kind for the comparison to mean something.
  const ContactStats c2 = two.contact_stats(), c3 = three.contact_stats();
  EXPECT_EQ(c2.particle_contacts, c3.particle_contacts);
  EXPECT_EQ(c2.wall_contacts, c3.wall_contacts);
  EXPECT_GT(c2.particle_contacts, 600u);
  EXPECT_GT(c2.wall_contacts, 40u);
  EXPECT_GT(f_scale, 1e-1);  // N: overlaps of up to 1e-5 m
  EXPECT_GT(t_scale, 1e-6);  // N m
  // Rounding only: a few ulps of the largest force, summed over a grain's contacts.
  EXPECT_LT(f_err, 1e-12 * f_scale) << f_err << " N of " << f_scale;
  EXPECT_LT(t_err, 1e-12 * t_scale) << t_err << " N m of " << t_scale;
}

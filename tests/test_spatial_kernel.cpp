// The paper's laws in 3D have a kernel of their own (ContactKernel::spatial_block: 1/r from
// r/r^2, the tangential velocity from 1/r^2 and 1/r, the Coulomb cap compared as squares). Here
// every pair of a jittered cubic lattice moving and spinning in all directions is evaluated
// independently, by brute force and Eigen's vector algebra written from physics.md 1.1 (n = d/|d|,
// xi = R_i + R_j - |d|, v_c = v_i - v_j - (R_i w_i + R_j w_j) x n, v_t = v_c - (v_c.n) n, F_t =
// -min(kappa_t |v_t|, mu F_n) v_t/|v_t|, torques -R n x F_t): forces and torques must agree to
// rounding.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <random>

#include "dem/contact_kernel.hpp"
#include "dem/neighbour_list.hpp"
#include "dem/revolved_wall.hpp"
#include "dem/simulation.hpp"
#include "tests/max_counting_nan.hpp"

using granflow::test_util::max_counting_nan;

using namespace granflow;

namespace {

constexpr double kRadius = 1e-3;        // m, the paper's grain
constexpr double kSpacing = 1.9975e-3;  // m: a lattice slightly tighter than the grains
constexpr double kMass = 4.0 / 3.0 * std::numbers::pi * kRadius * kRadius * kRadius * 3840.0;
constexpr double kInertia = 0.4 * kMass * kRadius * kRadius;
// The paper's constants (Sec. 3): k_n = 5e9 N m^-3/2, kappa_n = 300, kappa_t = 0.3, mu = 0.2.
const KuwabaraKonoNormal kNormal{5e9, 300.0};
const ViscousCoulombTangential kTangential{0.3, 0.2};

struct Grain {
  Vec<3> x, v, w;
  double r;
};

// Overlaps from zero to about 1e-5 m, pairs apart and a 0.2% spread of radii; half the grains
// slow (sticking contacts), half as fast as a hard impact, 20 m/s: contacts that slide (kappa_t
// |v_t| = 6 N against mu F_n = 4 N at the mean overlap) and separating ones whose normal force
// is clamped at zero (where xi < kappa_n xi_dot / k_n = 1.2e-6 m).
std::vector<Grain> jittered_cube(int side, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-2.5e-6, 2.5e-6), unit(-1.0, 1.0),
      radius(0.999 * kRadius, 1.001 * kRadius);
  std::bernoulli_distribution fast(0.5);
  auto random_vec = [&](double scale) {
    return Vec<3>(scale * unit(rng), scale * unit(rng), scale * unit(rng));
  };
  std::vector<Grain> g;
  for (int a = 0; a < side; ++a)
    for (int b = 0; b < side; ++b)
      for (int c = 0; c < side; ++c) {
        const double speed = fast(rng) ? 20.0 : 1e-3;  // m/s
        g.push_back({Vec<3>(a, b, c) * kSpacing + random_vec(2.5e-6), random_vec(speed),
                     random_vec(1e3 * speed), radius(rng)});
      }
  return g;
}

struct Reference {
  std::vector<Vec<3>> f, tau;
  int sliding = 0, sticking = 0, clamped = 0;
};

Reference brute_force(const std::vector<Grain>& g) {
  Reference ref;
  ref.f.assign(g.size(), Vec<3>::Zero());
  ref.tau.assign(g.size(), Vec<3>::Zero());
  for (std::size_t i = 0; i < g.size(); ++i)
    for (std::size_t j = i + 1; j < g.size(); ++j) {
      const Vec<3> d = g[i].x - g[j].x;
      const double dist = d.norm(), xi = g[i].r + g[j].r - dist;
      if (xi <= 0) continue;
      const Vec<3> n = d / dist, u = g[i].v - g[j].v;
      const double fn_raw = std::sqrt(xi) * (kNormal.k_n * xi - kNormal.kappa_n * n.dot(u));
      const double fn = std::max(0.0, fn_raw);
      ref.clamped += fn_raw < 0;
      const Vec<3> vc = u - (g[i].r * g[i].w + g[j].r * g[j].w).cross(n);
      const Vec<3> vt = vc - vc.dot(n) * n;
      const double viscous = kTangential.kappa_t * vt.norm(), cap = kTangential.mu * fn;
      Vec<3> ft = -kTangential.kappa_t * vt;
      if (viscous > cap) {
        ft = vt.norm() > 0 ? Vec<3>(-cap * vt / vt.norm()) : Vec<3>::Zero();
        ++ref.sliding;
      } else {
        ++ref.sticking;
      }
      const Vec<3> force = fn * n + ft, spin = n.cross(ft);
      ref.f[i] += force;
      ref.f[j] -= force;
      ref.tau[i] -= g[i].r * spin;
      ref.tau[j] -= g[j].r * spin;
    }
  return ref;
}

// The grains into a simulation, in order (id = index).
template <class Sim>
void add_grains(Sim& sim, const std::vector<Grain>& g) {
  for (std::size_t k = 0; k < g.size(); ++k) {
    sim.add_particle(g[k].x, g[k].v, g[k].r, kMass, kInertia, static_cast<std::int64_t>(k));
    sim.particles().w.back() = g[k].w;
  }
}

// The largest force and torque of the reference and the largest deviations from it of the
// simulation's (particles found by id).
struct Deviation {
  double f_scale = 0, t_scale = 0, f_err = 0, t_err = 0;
};
Deviation deviation(const Particles<3>& p, const Reference& ref) {
  Deviation d;
  for (std::size_t m = 0; m < p.size(); ++m) {
    const auto k = static_cast<std::size_t>(p.id[m]);
    d.f_scale = std::max(d.f_scale, ref.f[k].norm());
    d.t_scale = std::max(d.t_scale, ref.tau[k].norm());
    d.f_err = max_counting_nan(d.f_err, (p.f[m] - ref.f[k]).norm());
    d.t_err = max_counting_nan(d.t_err, (p.tau[m] - ref.tau[k]).norm());
  }
  return d;
}

}  // namespace

TEST(SpatialKernel, MatchesTheVectorLawToRounding) {
  const std::vector<Grain> grains = jittered_cube(10, 11);
  SimulationConfig<3> cfg;
  cfg.dt_s = 1e-8;
  cfg.gravity_m_s2 = Vec<3>::Zero();
  Simulation<3, KuwabaraKonoNormal, ViscousCoulombTangential> sim(kNormal, kTangential, cfg, {});
  add_grains(sim, grains);
  sim.prime();  // the forces of the state as set, from v and w (no prediction yet)
  const Reference ref = brute_force(grains);
  // Enough contacts of each kind for the comparison to mean something.
  EXPECT_GT(ref.sliding, 300);
  EXPECT_GT(ref.sticking, 300);
  EXPECT_GT(ref.clamped, 40);
  const auto& p = sim.particles();
  ASSERT_EQ(p.size(), grains.size());
  const auto [f_scale, t_scale, f_err, t_err] = deviation(p, ref);
  EXPECT_GT(f_scale, 1e-1);  // N: overlaps of up to 1e-5 m
  EXPECT_GT(t_scale, 1e-6);  // N m
  // Rounding only: a few ulps of the largest force, summed over a grain's contacts.
  EXPECT_LT(f_err, 1e-12 * f_scale) << f_err << " N of " << f_scale;
  EXPECT_LT(t_err, 1e-12 * t_scale) << t_err << " N m of " << t_scale;
}

// The wall contacts of the same laws (ContactKernel::wall: the pair kernel with a body of radius
// and speed zero) against the vector law written out for a rigid wall of infinite mass and
// radius: grains pressed into a tube, a plate with a hole and a funnel's cone (the experiment's
// walls of revolution), moving and spinning as above, each contact's force and torque to
// rounding.
namespace {

// The experiment's walls of revolution: a tube, a plate with a hole and a funnel's cone.
std::vector<RevolvedWall> tube_walls() {
  return {RevolvedWall::cylinder(0, 0, 3.5e-3, 0.0, 0.03, "tube"),
          RevolvedWall::annulus(0, 0, 1e-3, 3.5e-3, 0.0, "plate"),
          RevolvedWall(0, 0, 3.5e-3, 0.03, 8e-3, 0.04, "cone")};
}

// 1800 beads of the experiment (R = 0.275 mm) pressed into the walls by up to 5 um from either
// side, moving and spinning slowly (sticking) or at 20 m/s (sliding and clamped contacts).
std::vector<Grain> grains_on_walls(const std::vector<RevolvedWall>& walls) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), along(0.0, 1.0),
      phi(-std::numbers::pi, std::numbers::pi), overlap(0.0, 5e-6);
  std::bernoulli_distribution fast(0.5), inside(0.5);
  const double r = 0.275e-3;  // m, the experiment's bead
  std::vector<Grain> g;
  for (int k = 0; k < 1800; ++k) {
    const RevolvedWall& w = walls[k % walls.size()];
    // A point of the surface, the grain's centre r - xi from it along the meridian's normal.
    const double s = along(rng), a = phi(rng);
    const double rho = w.rho0_m + s * (w.rho1_m - w.rho0_m), y = w.y0_m + s * (w.y1_m - w.y0_m);
    const double len = std::hypot(w.rho1_m - w.rho0_m, w.y1_m - w.y0_m);
    const double side = inside(rng) ? 1.0 : -1.0, off = side * (r - overlap(rng));
    const double n_rho = -(w.y1_m - w.y0_m) / len, n_y = (w.rho1_m - w.rho0_m) / len;
    const double c_rho = rho + off * n_rho, c_y = y + off * n_y;
    const double speed = fast(rng) ? 20.0 : 1e-3;  // m/s
    const Vec<3> v(speed * unit(rng), speed * unit(rng), speed * unit(rng));
    const Vec<3> spin = Vec<3>(unit(rng), unit(rng), unit(rng)) * (1e3 * speed);
    g.push_back({Vec<3>(c_rho * std::cos(a), c_y, c_rho * std::sin(a)), v, spin, r});
  }
  return g;
}

// The vector law for a rigid wall of infinite mass and radius (physics.md 1.1 with R_j = 0,
// v_j = 0): the force and torque on the grain, and which regime the contact is in.
struct WallLaw {
  bool touching = false, sliding = false, clamped = false;
  Vec<3> force = Vec<3>::Zero(), torque = Vec<3>::Zero();
};
WallLaw wall_law(const Grain& g, const RevolvedWall& wall) {
  WallLaw out;
  const Vec<3> d = g.x - wall.closest_point(g.x);
  const double dist = d.norm(), xi = g.r - dist;
  if (xi <= 0) return out;
  out.touching = true;
  const Vec<3> n = d / dist, u = g.v;
  const double fn_raw = std::sqrt(xi) * (kNormal.k_n * xi - kNormal.kappa_n * n.dot(u));
  const double fn = std::max(0.0, fn_raw);
  out.clamped = fn_raw < 0;
  const Vec<3> vc = u - (g.r * g.w).cross(n);
  const Vec<3> vt = vc - vc.dot(n) * n;
  Vec<3> ft = -kTangential.kappa_t * vt;
  if (kTangential.kappa_t * vt.norm() > kTangential.mu * fn) {
    ft = -kTangential.mu * fn * vt / vt.norm();
    out.sliding = true;
  }
  out.force = fn * n + ft;
  out.torque = -g.r * n.cross(ft);
  return out;
}

}  // namespace

// The wall contacts of the same laws (ContactKernel::wall: the pair kernel with a body of radius
// and speed zero) against the vector law written out for a rigid wall: grains pressed into a
// tube, a plate with a hole and a funnel's cone (the experiment's walls of revolution), moving
// and spinning as above, each contact's force and torque to rounding.
TEST(SpatialKernel, WallContactsMatchTheVectorLawToRounding) {
  const std::vector<RevolvedWall> walls = tube_walls();
  const std::vector<Grain> grains = grains_on_walls(walls);
  Particles<3> p;
  for (std::size_t k = 0; k < grains.size(); ++k) {
    p.add(grains[k].x, grains[k].v, grains[k].r, kMass, kInertia, static_cast<std::int64_t>(k));
    p.w.back() = grains[k].w;
  }
  const double r = grains[0].r;
  NeighbourList<3> nl(0.1 * r);
  nl.build(p, walls, false);
  const ContactKernel<3, KuwabaraKonoNormal, ViscousCoulombTangential, RevolvedWall> kernel(
      kNormal, kTangential, 1e-8);
  const ContactHistory<3, false> none;
  const ContactInputs<3, RevolvedWall> in(p, p.v.data(), p.w.data(), nl, walls);
  int contacts = 0, sliding = 0, clamped = 0;
  double f_scale = 0, f_err = 0, t_scale = 0, t_err = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (auto e = nl.wall_begin[i]; e < nl.wall_begin[i + 1]; ++e) {
      const WallLaw ref = wall_law(grains[i], walls[nl.wall_entry[e]]);
      const auto c = kernel.wall(in, none, i, e);
      if (!ref.touching) {
        EXPECT_EQ(c.force.norm(), 0.0);
        continue;
      }
      ++contacts;
      sliding += ref.sliding;
      clamped += ref.clamped;
      f_scale = std::max(f_scale, ref.force.norm());
      t_scale = std::max(t_scale, ref.torque.norm());
      f_err = std::max(f_err, (c.force - ref.force).norm());
      t_err = std::max(t_err, (c.torque - ref.torque).norm());
    }
  EXPECT_GT(contacts, 1600);
  EXPECT_GT(sliding, 200);
  EXPECT_GT(contacts - sliding, 200);
  EXPECT_GT(clamped, 20);
  EXPECT_GT(f_scale, 1e-2);  // N
  EXPECT_LT(f_err, 1e-12 * f_scale) << f_err << " N of " << f_scale;
  EXPECT_LT(t_err, 1e-12 * t_scale) << t_err << " N m of " << t_scale;
}

// The step's own pass, where the 3D chunks take their rows' wall contacts beside the pairs
// (ContactKernel::gather_walls): each grain's summed force and torque from the walls and from
// the other grains (some of the beads on a wall overlap each other), against the vector laws
// by brute force, to rounding.
TEST(SpatialKernel, TheStepsWallContactsInChunksMatchTheVectorLaw) {
  const std::vector<RevolvedWall> walls = tube_walls();
  const std::vector<Grain> grains = grains_on_walls(walls);
  SimulationConfig<3> cfg;
  cfg.dt_s = 1e-8;
  cfg.gravity_m_s2 = Vec<3>::Zero();
  cfg.skin_m = 0.1 * grains[0].r;
  Simulation<3, KuwabaraKonoNormal, ViscousCoulombTangential, RevolvedWall> sim(
      kNormal, kTangential, cfg, walls);
  add_grains(sim, grains);
  sim.prime();
  Reference ref = brute_force(grains);
  const int pair_contacts = ref.sliding + ref.sticking;
  int wall_contacts = 0;
  for (std::size_t k = 0; k < grains.size(); ++k)
    for (const RevolvedWall& w : walls) {
      const WallLaw c = wall_law(grains[k], w);
      wall_contacts += c.touching;
      ref.f[k] += c.force;
      ref.tau[k] += c.torque;
    }
  EXPECT_GT(wall_contacts, 1600);
  EXPECT_GT(pair_contacts, 20);
  const auto& p = sim.particles();
  ASSERT_EQ(p.size(), grains.size());
  const auto [f_scale, t_scale, f_err, t_err] = deviation(p, ref);
  EXPECT_GT(f_scale, 1e-2);  // N
  EXPECT_LT(f_err, 1e-12 * f_scale) << f_err << " N of " << f_scale;
  EXPECT_LT(t_err, 1e-12 * t_scale) << t_err << " N m of " << t_scale;
}

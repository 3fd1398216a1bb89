// Binary collisions run through the engine itself (Simulation::step), compared with the
// analytic Hertz contact time, the Mueller-Poeschel restitution approximant and an independent
// GSL ODE solution (physics.md 1.4-1.6).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "collision_reference.hpp"
#include "dem/simulation.hpp"

using namespace granflow;
using granflow::testing::reference_collision;
using granflow::testing::restitution_pade;

namespace {

constexpr double kRadius = 1e-3;     // m, paper
constexpr double kDensity = 3840.0;  // kg/m^3, physics.md 1.3
constexpr double kMass = 4.0 / 3.0 * std::numbers::pi * kRadius * kRadius * kRadius * kDensity;
constexpr double kInertia = 0.4 * kMass * kRadius * kRadius;
constexpr double kKn = 5.0e9;      // N m^-3/2, paper (reading A)
constexpr double kKappaN = 300.0;  // N s m^-3/2, paper

struct Measured {
  double restitution;
  double duration_s;
  double energy_ratio;
};

// Runs a head-on collision at relative normal speed v: two grains (wall = false) or one grain
// against a wall segment (wall = true). Contact begins when the gap closes and ends when the
// normal force returns to zero; both instants are interpolated linearly between steps.
template <class Normal>
Measured collide(const Normal& law, double v, bool wall, double steps_per_contact) {
  const double m_eff = wall ? kMass : 0.5 * kMass;
  const double t_c = law.contact_time(m_eff, v);
  SimulationConfig<2> cfg;
  cfg.dt_s = t_c / steps_per_contact;
  cfg.skin_m = 0.5 * kRadius;
  std::vector<Wall<2>> walls;
  if (wall) walls.emplace_back(Vec<2>(-1.0, 0.0), std::array<Vec<2>, 1>{Vec<2>(2.0, 0.0)}, "floor");
  Simulation<2, Normal, NoTangential> sim(law, NoTangential{}, cfg, walls);
  const double gap = 0.3 * v * cfg.dt_s * 10;  // contact starts within the first steps
  if (wall) {
    sim.add_particle(Vec<2>(0.0, kRadius + gap), Vec<2>(0.0, -v), kRadius, kMass, kInertia, 0);
  } else {
    sim.add_particle(Vec<2>(-kRadius - gap / 2, 0.0), Vec<2>(v / 2, 0.0), kRadius, kMass, kInertia,
                     0);
    sim.add_particle(Vec<2>(kRadius + gap / 2, 0.0), Vec<2>(-v / 2, 0.0), kRadius, kMass, kInertia,
                     1);
  }
  sim.prime();
  const double e0 = sim.kinetic_energy();
  auto state = [&](double& xi, double& xi_dot) {
    const auto& p = sim.particles();
    if (wall) {
      xi = kRadius - p.x[0].y();
      xi_dot = -p.v[0].y();
    } else {
      xi = 2 * kRadius - (p.x[1].x() - p.x[0].x());
      xi_dot = -(p.v[1].x() - p.v[0].x());
    }
  };
  // The force before the clamp at zero: its sign change is the end of a viscoelastic contact.
  auto raw_force = [&](double x, double xd) {
    if constexpr (requires { law.kappa_n; }) {
      return law.elastic_force(x) + law.kappa_n * std::sqrt(x) * xd;
    } else if constexpr (requires { law.gamma_n; }) {
      return law.elastic_force(x) + law.gamma_n * xd;
    } else {
      (void)xd;
      return law.elastic_force(x);
    }
  };
  double xi, xid;
  state(xi, xid);
  double t_start = -1, t_end = -1;
  double prev_xi = xi, prev_f = 0.0, prev_t = sim.time();
  for (int k = 0; k < 100 * static_cast<int>(steps_per_contact) && t_end < 0; ++k) {
    sim.step();
    state(xi, xid);
    const double f = xi > 0 ? raw_force(xi, xid) : 0.0;
    const double step = sim.time() - prev_t;
    if (t_start < 0) {
      if (xi > 0) t_start = prev_t + step * (-prev_xi) / (xi - prev_xi);
    } else if (xi <= 0) {
      t_end = prev_t + step * prev_xi / (prev_xi - xi);
    } else if (f <= 0 && prev_f > 0) {
      t_end = prev_t + step * prev_f / (prev_f - f);
    }
    prev_xi = xi;
    prev_f = f;
    prev_t = sim.time();
  }
  // Let the grains separate fully before reading the outgoing speed.
  for (int k = 0; k < 5 * static_cast<int>(steps_per_contact); ++k) sim.step();
  state(xi, xid);
  return {-xid / v, t_end - t_start, sim.kinetic_energy() / e0};
}

}  // namespace

TEST(Collision, ElasticHertzDurationAndEnergy) {
  // kappa_n = 0: t_c = 3.218 (m_eff/k)^{2/5} v^{-1/5} (physics.md 1.4) within 0.5%; energy back
  // to 1e-6.
  const HertzNormal law{kKn};
  for (double v : {0.01, 1.0, 4.0}) {
    for (bool wall : {false, true}) {
      const double m_eff = wall ? kMass : 0.5 * kMass;
      const double t_analytic = 3.218065 * std::pow(m_eff / kKn, 0.4) * std::pow(v, -0.2);
      const Measured m = collide(law, v, wall, 1000);
      EXPECT_NEAR(m.duration_s / t_analytic, 1.0, 5e-3) << "v=" << v << " wall=" << wall;
      EXPECT_NEAR(m.energy_ratio, 1.0, 1e-6) << "v=" << v << " wall=" << wall;
      EXPECT_NEAR(m.restitution, 1.0, 1e-6);
    }
  }
}

TEST(Collision, ViscoelasticRestitutionMatchesPadeAndOde) {
  // Reading A of physics.md 1.2; beta = (3/2) A (k/m_eff)^{2/5} with A = 2 kappa/(3 k).
  const KuwabaraKonoNormal law{kKn, kKappaN};
  for (bool wall : {false, true}) {
    const double m_eff = wall ? kMass : 0.5 * kMass;
    const double beta = (kKappaN / kKn) * std::pow(kKn / m_eff, 0.4);
    for (double v : {0.01, 1.0, 4.0}) {
      const Measured m = collide(law, v, wall, 200);
      const auto ref = reference_collision([&](double xi, double xd) { return law.force(xi, xd); },
                                           m_eff, v, law.contact_time(m_eff, v));
      EXPECT_NEAR(m.restitution, restitution_pade(beta, v), 2e-3) << "v=" << v << " wall=" << wall;
      EXPECT_NEAR(m.restitution, ref.restitution, 1e-3) << "v=" << v << " wall=" << wall;
      EXPECT_NEAR(m.duration_s / ref.duration_s, 1.0, 1e-2) << "v=" << v << " wall=" << wall;
    }
  }
}

TEST(Collision, PhysicsTableValues) {
  // Independent check of the ODE reference against physics.md 1.6 (rho 3840, pp): e(ODE) =
  // 0.9775 / 0.9448 / 0.9280 at 0.01 / 1 / 4 m/s.
  const KuwabaraKonoNormal law{kKn, kKappaN};
  const double m_eff = 0.5 * kMass;
  const double expected[] = {0.9775, 0.9448, 0.9280};
  const double speeds[] = {0.01, 1.0, 4.0};
  for (int k = 0; k < 3; ++k) {
    const auto ref = reference_collision([&](double xi, double xd) { return law.force(xi, xd); },
                                         m_eff, speeds[k], law.contact_time(m_eff, speeds[k]));
    EXPECT_NEAR(ref.restitution, expected[k], 6e-5);
  }
}

TEST(Collision, LinearSpringDashpotRestitution) {
  // Linear law: e = exp(-pi g / w), w = sqrt(k/m - g^2), g = gamma/(2m), t_c = pi/w, exactly
  // (no clamp effect for this check: compare with the ODE, which applies the same clamp).
  const LinearNormal law{1e4, 0.05};
  const double m_eff = 0.5 * kMass;
  const Measured m = collide(law, 1.0, false, 500);
  const auto ref = reference_collision([&](double xi, double xd) { return law.force(xi, xd); },
                                       m_eff, 1.0, law.contact_time(m_eff, 1.0));
  EXPECT_NEAR(m.restitution, ref.restitution, 1e-3);
  EXPECT_NEAR(m.duration_s / ref.duration_s, 1.0, 1e-2);
}

// Binary collisions run through the engine itself (Simulation::step), compared with the
// analytic Hertz contact time, the Mueller-Poeschel restitution approximant and an independent
// GSL ODE solution (physics.md 1.4-1.6).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dem/binary_collision.hpp"
#include "dem/collision_reference.hpp"

using namespace granflow;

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
Measured collide(const Normal& law, double v, bool wall, double steps_per_contact,
                 Integrator integrator = Integrator::velocity_verlet) {
  CollisionSetup c;
  c.integrator = integrator;
  c.radius_m = kRadius;
  c.mass_kg = kMass;
  c.speed_m_s = v;
  c.wall = wall;
  c.dt_s = law.contact_time(wall ? kMass : 0.5 * kMass, v) / steps_per_contact;
  const CollisionOutcome o = run_binary_collision(law, c);
  return {o.restitution, o.duration_s, o.energy_ratio};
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

TEST(Collision, GearPredictorCorrector) {
  // The second integrator. Elastic Hertz: the energy error at 50 and 100 steps per contact is
  // below 1e-6 and falls by more than 8x per halving of dt (faster than Verlet's 4x; measured
  // about 14x). Viscoelastic: restitution within 1e-3 of the GSL ODE solution at 50 steps per
  // contact, grain-grain and grain-wall.
  for (bool wall : {false, true}) {
    const double e50 =
        std::abs(collide(HertzNormal{kKn}, 1.0, wall, 50, Integrator::gear5).energy_ratio - 1);
    const double e100 =
        std::abs(collide(HertzNormal{kKn}, 1.0, wall, 100, Integrator::gear5).energy_ratio - 1);
    EXPECT_LT(e50, 1e-6) << "wall=" << wall;
    EXPECT_LT(e100, e50 / 8) << "wall=" << wall;
    const KuwabaraKonoNormal law{kKn, kKappaN};
    for (double v : {0.01, 1.0, 4.0}) {
      const double m_eff = wall ? kMass : 0.5 * kMass;
      const auto ref = reference_collision([&](double xi, double xd) { return law.force(xi, xd); },
                                           m_eff, v, law.contact_time(m_eff, v));
      EXPECT_NEAR(collide(law, v, wall, 50, Integrator::gear5).restitution, ref.restitution, 1e-3)
          << "v=" << v << " wall=" << wall;
    }
  }
}

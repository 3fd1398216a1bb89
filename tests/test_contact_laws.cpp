// Contact laws as values, without a Simulation: force shapes, the clamp, energies, analytic
// contact times and the one mixing path shared by pair and wall contacts.
#include <gtest/gtest.h>

#include <cmath>

#include "dem/collision_reference.hpp"
#include "dem/contact_laws.hpp"
#include "dem/vec.hpp"

using namespace granflow;

TEST(ContactLaws, KuwabaraKonoShapeAndClamp) {
  const KuwabaraKonoNormal law{5e9, 300};
  const double xi = 1e-6;
  EXPECT_DOUBLE_EQ(law.force(xi, 0.0), 5e9 * std::pow(xi, 1.5));
  EXPECT_DOUBLE_EQ(law.force(xi, 0.1), 5e9 * std::pow(xi, 1.5) + 300 * std::sqrt(xi) * 0.1);
  // Fast separation would give an attractive force: clamped to zero.
  EXPECT_EQ(law.force(xi, -100.0), 0.0);
  // Elastic energy is the integral of the elastic force.
  const double h = 1e-12;
  EXPECT_NEAR((law.elastic_energy(xi + h) - law.elastic_energy(xi - h)) / (2 * h),
              law.elastic_force(xi), 1e-6 * law.elastic_force(xi));
  EXPECT_NEAR(law.stiffness(xi), 1.5 * 5e9 * std::sqrt(xi), 1e-9);
}

TEST(ContactLaws, HertzConstants) {
  // 2.943275 = (4/5) Gamma(2/5) Gamma(1/2) / Gamma(9/10) (physics.md 1.4).
  const double c = 0.8 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
  EXPECT_NEAR(kHertzTimeConstant, c, 1e-6);
  const HertzNormal law{5e9};
  const double m = 8.0425e-6, v = 1.0;
  // physics.md 1.6: t_c = 3.892e-6 s, xi_max = 1.32e-6 m at v = 1 m/s (pp, rho 3840).
  EXPECT_NEAR(law.contact_time(m, v), 3.892e-6, 0.002e-6);
  EXPECT_NEAR(law.max_overlap(m, v), 1.32e-6, 0.01e-6);
}

TEST(ContactLaws, LinearContactTime) {
  const LinearNormal law{1e4, 0.0};
  EXPECT_NEAR(law.contact_time(1e-5, 1.0), M_PI * std::sqrt(1e-5 / 1e4), 1e-15);
}

TEST(ContactLaws, ViscousCoulombCap) {
  const ViscousCoulombTangential t{0.3, 0.2};
  // Below the cap the force is viscous, above it is mu F_n.
  EXPECT_DOUBLE_EQ(t.factor(1e-4, 1.0) * 1e-4, 0.3 * 1e-4);
  EXPECT_DOUBLE_EQ(t.factor(10.0, 1.0) * 10.0, 0.2);
  EXPECT_EQ(t.factor(0.0, 0.0), 0.3);
}

TEST(ContactLaws, MixingPathWallIsInfiniteBody) {
  const auto pp = effective_pair(1.0 / 2e-5, 1.0 / 2e-5, 1e3, 1e3);
  EXPECT_NEAR(pp.m_eff, 1e-5, 1e-20);
  EXPECT_NEAR(pp.r_eff, 0.5e-3, 1e-18);
  const auto pw = effective_pair(1.0 / 2e-5, 0.0, 1e3, 0.0);
  EXPECT_NEAR(pw.m_eff, 2e-5, 1e-20);
  EXPECT_NEAR(pw.r_eff, 1e-3, 1e-18);
}

TEST(ContactLaws, PadeReproducesSeriesCoefficients) {
  // Expanding the Pade gives e = 1 - C1 x^2 + C2 x^4 + ... (physics.md 1.5): check C1 at small x.
  const double c1 = std::sqrt(M_PI) * std::tgamma(0.6) /
                    (std::pow(2.0, 0.2) * std::pow(5.0, 0.4) * std::tgamma(2.1));
  EXPECT_NEAR(c1, 1.15344, 1e-5);
  const double x = 1e-3;  // beta^{1/2} v^{1/10} with v = 1
  const double e = granflow::restitution_pade(x * x, 1.0);
  EXPECT_NEAR((1.0 - e) / (x * x), c1, 1e-3);
}

// The tangential laws as values, without a simulation (dem/contact_laws.hpp).
TEST(ContactLaws, ViscousCoulombPlanarFormIsTheVectorLawAlongTheTangent) {
  const ViscousCoulombTangential law{0.3, 0.2};
  const Vec<2> t(-0.6, 0.8);  // a unit tangent
  for (double v : {-3.0, -0.4, -1e-3, 0.0, 2e-4, 0.05, 1.7})
    for (double fn : {0.0, 1e-3, 0.02, 0.5, 4.0}) {
      const double planar = law.planar_force(v, fn);
      const Vec<2> vec = law.force(Vec<2>(v * t), fn);
      // Sticking: -kappa_t v exactly; sliding: mu F_n against v (the vector form divides by |v|).
      EXPECT_NEAR(planar, vec.dot(t), 1e-15 * (1 + std::abs(planar))) << v << " " << fn;
      EXPECT_EQ(std::abs(planar), std::min(0.3 * std::abs(v), 0.2 * fn)) << v << " " << fn;
      EXPECT_LE(planar * v, 0.0) << "friction opposes the slip";
    }
}

TEST(ContactLaws, CundallStrackSpringSticksThenSlidesAtTheCap) {
  const CundallStrackTangential law{2e6, 0.0, 0.2};
  const Vec<3> n(0, 0, 1), v(0.01, 0, 0);
  const double dt = 1e-6, fn = 1.0;
  Vec<3> spring = Vec<3>::Zero();
  // Sticking: the spring grows by dt v a step and pushes back with k_t times it.
  for (int k = 1; k <= 5; ++k) {
    const Vec<3> f = law.force<true>(v, n, fn, spring, dt);
    EXPECT_NEAR(spring.x(), k * dt * 0.01, 1e-18);
    EXPECT_NEAR(f.x(), -2e6 * k * dt * 0.01, 1e-12);
  }
  // Evaluated without advancing, the spring stays.
  const Vec<3> before = spring;
  (void)law.force<false>(v, n, fn, spring, dt);
  EXPECT_EQ(spring, before);
  // Stretched past mu F_n / k_t = 1e-7 m it slides: the force is the cap, the spring shortened to
  // carry exactly that.
  for (int k = 0; k < 100; ++k) (void)law.force<true>(v, n, fn, spring, dt);
  const Vec<3> f = law.force<true>(v, n, fn, spring, dt);
  EXPECT_NEAR(f.norm(), 0.2 * fn, 1e-12);
  EXPECT_NEAR(spring.norm(), 0.2 * fn / 2e6, 1e-18);
  // A spring out of the tangent plane is turned into it first.
  Vec<3> tilted(1e-8, 0, 1e-8);
  (void)law.force<true>(Vec<3>::Zero().eval(), n, fn, tilted, dt);
  EXPECT_EQ(tilted.z(), 0.0);
}

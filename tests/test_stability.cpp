// Stiff and extreme cases (issue 5): the engine either stays accurate or the set-up check stops
// it with a message. Binary collisions through the engine against the independent GSL ODE
// reference; energy conservation order without damping; overdamped contacts never attract;
// grains that start overlapped release exactly their stored elastic energy; the time step near
// and beyond its limit.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "dem/binary_collision.hpp"
#include "dem/collision_reference.hpp"
#include "dem/overlap_diagnosis.hpp"
#include "dem/run_driver.hpp"
#include "dem/scene.hpp"

using namespace granflow;

namespace {
constexpr double kM = 1.6085e-5, kR = 1e-3;  // paper grain, sphere mass (physics.md 1.3)
const KuwabaraKonoNormal kPaper{5e9, 300};   // paper, reading A

double ode_restitution(const KuwabaraKonoNormal& law, double m_eff, double v) {
  return reference_collision([&](double x, double xd) { return law.force(x, xd); }, m_eff, v,
                             law.contact_time(m_eff, v))
      .restitution;
}

CollisionOutcome collide(const KuwabaraKonoNormal& law, double v, bool wall,
                         double steps_per_contact) {
  CollisionSetup c;
  c.speed_m_s = v;
  c.wall = wall;
  c.dt_s = law.contact_time(wall ? kM : 0.5 * kM, v) / steps_per_contact;
  return run_binary_collision(law, c);
}
}  // namespace

TEST(Stability, StiffContactsUpTo1000TimesThePaper) {
  for (double f : {10.0, 100.0, 1000.0}) {
    const KuwabaraKonoNormal stiff{5e9 * f, 300 * std::pow(f, 0.6)};  // same restitution curve
    const CollisionOutcome o = collide(stiff, 2.0, false, 50);
    ASSERT_TRUE(o.finite);
    EXPECT_NEAR(o.restitution, ode_restitution(stiff, 0.5 * kM, 2.0), 2e-3) << "k x " << f;
    EXPECT_NEAR(o.restitution, ode_restitution(kPaper, 0.5 * kM, 2.0), 2e-3) << "k x " << f;
  }
}

TEST(Stability, FastImpactsUpTo50MetresPerSecond) {
  for (double v : {10.0, 25.0, 50.0}) {
    for (bool wall : {false, true}) {
      const CollisionOutcome o = collide(kPaper, v, wall, 50);
      ASSERT_TRUE(o.finite);
      EXPECT_NEAR(o.restitution, ode_restitution(kPaper, wall ? kM : 0.5 * kM, v), 2e-3) << v;
      EXPECT_LT(o.max_overlap_m / kR, 0.05) << v;  // below the in-run guard's threshold
    }
  }
  // A step chosen for the paper's 2.42 m/s arrivals still resolves a 50 m/s impact (the Hertz
  // contact shortens only as v^(-1/5)).
  CollisionSetup c;
  c.speed_m_s = 50;
  c.dt_s = kPaper.contact_time(0.5 * kM, 2.42) / 50;
  const CollisionOutcome o = run_binary_collision(kPaper, c);
  EXPECT_NEAR(o.restitution, ode_restitution(kPaper, 0.5 * kM, 50), 5e-3);
}

TEST(Stability, ZeroDampingConservesEnergyToSecondOrder) {
  const HertzNormal elastic{5e9};
  double previous = 0;
  for (double steps : {25.0, 50.0, 100.0}) {
    CollisionSetup c;
    c.speed_m_s = 2.0;
    c.dt_s = elastic.contact_time(0.5 * kM, 2.0) / steps;
    const CollisionOutcome o = run_binary_collision(elastic, c);
    const double err = std::abs(o.energy_ratio - 1.0);
    EXPECT_LT(err, 1e-4) << steps;
    EXPECT_GT(err, 1e-12) << steps;  // measurable, so the order check below means something
    if (previous > 0) {
      EXPECT_GT(previous / err, 3.0) << "error must fall as dt^2";
    }
    previous = err;
  }
}

TEST(Stability, MaximalDampingNeverAttractsNorSticks) {
  // kappa_n 1e4 times the paper's: an overdamped contact. At a step within the damping limit
  // the grains stop approaching, the clamped force never pulls, and they part (slowly).
  const KuwabaraKonoNormal sticky{5e9, 3e6};
  CollisionSetup c;
  c.speed_m_s = 1.0;
  const double gamma = sticky.damping(sticky.max_overlap(0.5 * kM, 1.0));
  c.dt_s = std::min(sticky.contact_time(0.5 * kM, 1.0) / 50, 0.25 * 0.5 * kM / gamma);
  const CollisionOutcome o = run_binary_collision(sticky, c);
  ASSERT_TRUE(o.finite);
  EXPECT_GE(o.min_normal_force_N, 0.0);
  EXPECT_GE(o.restitution, 0.0);
  EXPECT_LT(o.restitution, 0.2);
  EXPECT_NEAR(o.restitution, ode_restitution(sticky, 0.5 * kM, 1.0), 2e-3);
  // The set-up check knows the damping limit: the auto step respects it, a larger one is refused.
  Scene s = scene_from_text("", {"contact.kappa_n=3e6"});
  const TimeStepCheck t = check_time_step(s);
  EXPECT_LE(t.dt_s, t.damping_limit_s);
  std::ostringstream dt;
  dt.precision(17);
  dt << 4 * t.damping_limit_s;
  Scene bad = scene_from_text("", {"contact.kappa_n=3e6", "run.dt_s=" + dt.str()});
  EXPECT_THROW(check_time_step(bad), SceneError);
}

TEST(Stability, StartingOverlappedReleasesTheStoredEnergy) {
  // 10% of R overlap with a wall (elastic law): the grain is pushed out with exactly the stored
  // energy (2/5) k xi^{5/2}; fast (about 160 m/s), but no explosion of the integration.
  const HertzNormal elastic{5e9};
  CollisionSetup c;
  c.wall = true;
  c.speed_m_s = 0.0;
  c.initial_overlap_m = 0.1 * kR;
  const double stored = elastic.elastic_energy(0.1 * kR);
  const double v_out = std::sqrt(2 * stored / kM);
  c.dt_s = elastic.contact_time(kM, v_out) / 100;
  const CollisionOutcome o = run_binary_collision(elastic, c);
  ASSERT_TRUE(o.finite);
  EXPECT_NEAR(o.restitution / v_out, 1.0, 1e-3);  // outgoing speed from the energy balance
  // And the in-run guard would have refused this start: 10% R is above its 5% threshold.
  EXPECT_GT(o.max_overlap_m / kR, scene_from_text("", {}).max_overlap_fraction);
}

TEST(Stability, TimeStepAroundItsLimit) {
  // Below the limit (0.5, 0.9 x): accurate; above it (1.1, 2 x): refused at set-up with the
  // numbers. The limit is t_contact / guard.min_steps_per_contact at the largest expected impact.
  Scene s = scene_from_text("", {});
  const TimeStepCheck t = check_time_step(s);
  const double steps_at_limit = t.contact_time_s / t.dt_limit_s;
  for (double factor : {0.5, 0.9}) {
    const CollisionOutcome o = collide(kPaper, t.impact_speed_m_s, false, steps_at_limit / factor);
    EXPECT_NEAR(o.restitution, ode_restitution(kPaper, 0.5 * kM, t.impact_speed_m_s), 5e-3)
        << factor;
  }
  for (double factor : {1.1, 2.0}) {
    std::ostringstream dt;
    dt.precision(17);
    dt << t.dt_limit_s * factor;
    Scene above = scene_from_text("", {"run.dt_s=" + dt.str()});
    try {
      check_time_step(above);
      FAIL() << factor;
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find("stability limit"), std::string::npos);
      EXPECT_NE(std::string(e.what()).find("dt / t_contact"), std::string::npos);
    }
  }
}

// The largest dt the set-up check advises is itself accepted: it is printed rounded down (to
// nearest, 6 digits, about half the limits printed a value just above themselves).
TEST(Stability, AdvisedTimeStepLimitIsAccepted) {
  for (const char* softening : {"1", "3", "10", "30", "100", "300", "1000", "7", "70", "700"}) {
    const std::vector<std::string> base = {std::string("contact.stiffness_scale=") + softening};
    auto with_dt = [&](const std::string& dt) {
      auto sets = base;
      sets.push_back("run.dt_s=" + dt);
      return scene_from_text("", sets);
    };
    Scene too_large = with_dt("1e-4");
    std::string message;
    try {
      check_time_step(too_large);
      FAIL() << "dt = 1e-4 s accepted at softening " << softening;
    } catch (const SceneError& e) {
      message = e.what();
    }
    const std::string key = "allowed: (0, ";
    const auto at = message.find(key);
    ASSERT_NE(at, std::string::npos) << message;
    const std::string advised =
        message.substr(at + key.size(), message.find(']', at) - at - key.size());
    Scene s = with_dt(advised);
    EXPECT_NO_THROW(check_time_step(s))
        << "advised dt " << advised << " s refused, softening " << softening;
  }
}

// The overlap guard tells impacts from load. At the study's softening (f = 100) a grain arriving
// at 7.97 m/s presses 0.058 R on the floor (physics.md 1.4): the 0.0524 R trip of the
// v0 = 4 m/s search was an impact. Softened 1e5 times and fed gently (0.5 m/s: 0.10 R on the
// floor), the bottom grain of a resting column of 2000 grains carries their weight at
// xi = (N m g / k_n)^(2/3) = 0.34 R: load, which no arrival speed explains.
TEST(Stability, OverlapGuardTellsLoadFromImpact) {
  auto softened = [](double f) { return KuwabaraKonoNormal{5e9 / f, 300 * std::pow(f, -0.6)}; };
  auto facts = [](const KuwabaraKonoNormal& law, double found, double v) {
    return OverlapFacts{found, law.max_overlap(kM, v) / kR, law.max_overlap(0.5 * kM, v) / kR, v};
  };
  const OverlapFacts impact = facts(softened(100), 0.0524, 7.97);
  EXPECT_NEAR(impact.wall_impact_over_radius, 0.0579, 5e-4);
  EXPECT_FALSE(overlap_is_load(impact));
  EXPECT_NE(explain_overlap(impact).find("impacts explain"), std::string::npos);

  const KuwabaraKonoNormal silo = softened(1e5);
  const double column = 2000 * kM * 9.8;  // N, the weight on the bottom contact
  const double xi_static = std::pow(column / silo.k_n, 2.0 / 3.0);
  EXPECT_NEAR(silo.elastic_force(xi_static) / column, 1.0, 1e-12);
  const OverlapFacts load = facts(silo, xi_static / kR, 0.5);
  EXPECT_NEAR(load.found_over_radius, 0.34, 0.01);
  EXPECT_NEAR(load.wall_impact_over_radius, 0.10, 0.01);
  EXPECT_TRUE(overlap_is_load(load));
  EXPECT_NE(explain_overlap(load).find("comes from load"), std::string::npos);
  EXPECT_NE(explain_overlap(load).find("contact.stiffness_scale"), std::string::npos);
}

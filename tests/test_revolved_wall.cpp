// Walls of revolution (dem/revolved_wall.hpp), the parts of the paper's experiment (a tube, a
// plate with a circular orifice, a funnel): the nearest point against the analytic distances to
// a cylinder, an annulus's face and rim and a cone's meridian line, against a finely sampled
// surface, and through the engine: an elastic grain in a closed tube keeps its energy and its
// angular momentum about the axis (a frictionless surface of revolution pushes through the
// axis, so only an exact geometry keeps it), and a grain falling onto an orifice's rim is pushed
// towards the axis and falls through.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "dem/revolved_wall.hpp"
#include "dem/simulation.hpp"

using namespace granflow;

namespace {

constexpr double kPi = std::numbers::pi;
// The experiment's tube and beads (Huang et al. 2006, Sec. 2): inner diameter 7.0 mm, beads of
// 0.55 mm diameter, 3.84 g/cm^3.
constexpr double kTubeR = 3.5e-3;                                               // m
constexpr double kBeadR = 0.275e-3;                                             // m
constexpr double kBeadM = 4.0 / 3.0 * kPi * kBeadR * kBeadR * kBeadR * 3840.0;  // kg
constexpr double kBeadI = 0.4 * kBeadM * kBeadR * kBeadR;                       // kg m^2

// A point at radius rho, azimuth phi (from +x towards +z) and height y about the axis (ax, az).
Vec<3> at(double rho, double phi, double y, double ax = 0, double az = 0) {
  return Vec<3>(ax + rho * std::cos(phi), y, az + rho * std::sin(phi));
}

double radius_of(const Vec<3>& p, double ax = 0, double az = 0) {
  return std::hypot(p.x() - ax, p.z() - az);
}

}  // namespace

TEST(RevolvedWall, TheInsideOfACylinderIsTheRadialGap) {
  const auto tube = RevolvedWall::cylinder(0.01, -0.02, kTubeR, 0.0, 0.05, "tube");
  for (double rho : {0.0, 0.4e-3, 2.0e-3, 3.2e-3, 4.1e-3})
    for (double phi : {0.0, 0.7, 2.5, -1.9}) {
      const Vec<3> p = at(rho, phi, 0.02, 0.01, -0.02);
      EXPECT_NEAR(tube.distance(p), std::abs(kTubeR - rho), 1e-15) << rho << " " << phi;
      const Vec<3> c = tube.closest_point(p);
      EXPECT_NEAR(radius_of(c, 0.01, -0.02), kTubeR, 1e-15);
      EXPECT_NEAR(c.y(), 0.02, 1e-15);
      if (rho > 0) {
        EXPECT_NEAR((c - at(kTubeR, phi, 0.02, 0.01, -0.02)).norm(), 0.0, 1e-15);
      }
    }
  // Beyond its ends the nearest point is the end circle.
  EXPECT_NEAR(tube.distance(at(3.0e-3, 1.0, 0.051, 0.01, -0.02)), std::hypot(0.5e-3, 1e-3), 1e-15);
}

TEST(RevolvedWall, APlateWithAHoleHasAFaceARimAndAnAxis) {
  const double r_in = 1.5e-3;
  const auto plate = RevolvedWall::annulus(0, 0, r_in, kTubeR, 0.0, "plate");
  EXPECT_NEAR(plate.distance(at(2.5e-3, 0.3, 0.8e-3)), 0.8e-3, 1e-15);   // over the face
  EXPECT_NEAR(plate.distance(at(2.0e-3, 2.0, -0.5e-3)), 0.5e-3, 1e-15);  // under it
  // Over the hole the nearest point is on the rim, a circle of radius r_in in the grain's
  // meridian.
  const Vec<3> over_hole = at(1.0e-3, 1.2, 0.3e-3);
  EXPECT_NEAR(plate.distance(over_hole), std::hypot(0.5e-3, 0.3e-3), 1e-15);
  EXPECT_NEAR((plate.closest_point(over_hole) - at(r_in, 1.2, 0.0)).norm(), 0.0, 1e-15);
  // On the axis every rim point is as near.
  EXPECT_NEAR(plate.distance(Vec<3>(0, 0.4e-3, 0)), std::hypot(r_in, 0.4e-3), 1e-15);
  // A closed bottom is the disc from the axis.
  const auto disc = RevolvedWall::annulus(0, 0, 0.0, kTubeR, 0.0, "bottom");
  EXPECT_NEAR(disc.distance(at(0.2e-3, 0.0, 0.6e-3)), 0.6e-3, 1e-15);
}

TEST(RevolvedWall, AConeIsItsMeridianLine) {
  // A funnel of 60 degrees' half-opening (the experiment's, Sec. 2) from an outlet of 1 mm radius.
  const double half = kPi / 3, r0 = 1e-3, len = 6e-3;
  const double r1 = r0 + len * std::sin(half), y1 = len * std::cos(half);
  const RevolvedWall cone(0, 0, r0, 0.0, r1, y1, "funnel");
  // Distance to the segment in the meridian plane, by the 2D cross product with the unit tangent.
  const double ur = std::sin(half), uy = std::cos(half);
  for (double s : {1e-3, 3e-3, 5e-3})
    for (double off : {-0.4e-3, 0.3e-3}) {
      const double rho = r0 + s * ur - off * uy, y = s * uy + off * ur;  // `off` along the normal
      const Vec<3> p = at(rho, 0.9, y);
      EXPECT_NEAR(cone.distance(p), std::abs(off), 1e-15) << s << " " << off;
    }
}

// The nearest point against the least distance over a fine sampling of the surface: never
// farther than a sample, and within the sampling's spacing of the best one.
TEST(RevolvedWall, TheNearestPointIsNearerThanEverySampleOfTheSurface) {
  const RevolvedWall walls[] = {RevolvedWall::cylinder(0, 0, kTubeR, 0.0, 4e-3, "tube"),
                                RevolvedWall::annulus(0, 0, 1.2e-3, kTubeR, 0.0, "plate"),
                                RevolvedWall(0, 0, 1e-3, 0.0, 3.5e-3, 4e-3, "cone")};
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> rho(0.0, 5e-3), phi(-kPi, kPi), y(-2e-3, 6e-3);
  constexpr int kPhi = 720, kAlong = 400;
  for (const auto& w : walls) {
    const double len = std::hypot(w.rho1_m - w.rho0_m, w.y1_m - w.y0_m);
    const double spacing = std::max(2 * kPi * std::max(w.rho0_m, w.rho1_m) / kPhi, len / kAlong);
    for (int trial = 0; trial < 40; ++trial) {
      const Vec<3> p = at(rho(rng), phi(rng), y(rng));
      double best = INFINITY;
      for (int a = 0; a < kPhi; ++a)
        for (int t = 0; t <= kAlong; ++t) {
          const double s = static_cast<double>(t) / kAlong;
          const Vec<3> q = at(w.rho0_m + s * (w.rho1_m - w.rho0_m), 2 * kPi * a / kPhi,
                              w.y0_m + s * (w.y1_m - w.y0_m));
          best = std::min(best, (p - q).norm());
        }
      const double d = w.distance(p);
      EXPECT_LE(d, best + 1e-15) << w.label;
      EXPECT_LT(best - d, spacing) << w.label;
    }
  }
}

// The neighbour search tests every grain against every wall by the meridian plane's distance
// (squared_distance: one root, no division); the force takes the nearest point itself. The two
// must agree, or a listed wall would touch where the kernel sees a gap (or the reverse).
TEST(RevolvedWall, TheSearchsDistanceIsTheKernelsNearestPoint) {
  const RevolvedWall walls[] = {RevolvedWall::cylinder(0.1, -0.2, kTubeR, 0.0, 4e-3, "tube"),
                                RevolvedWall::annulus(0.1, -0.2, 1.2e-3, kTubeR, 0.0, "plate"),
                                RevolvedWall(0.1, -0.2, 1e-3, 0.0, 3.5e-3, 4e-3, "cone")};
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> rho(0.0, 5e-3), phi(-kPi, kPi), y(-2e-3, 6e-3);
  for (const auto& w : walls)
    for (int trial = 0; trial < 2000; ++trial) {
      const Vec<3> p = at(rho(rng), phi(rng), y(rng), 0.1, -0.2);
      const double from_point = (p - w.closest_point(p)).norm();
      // Rounding of positions 0.2 m from the origin: 1e-16 m relative to them, 1e-15 here.
      EXPECT_NEAR(w.distance(p), from_point, 1e-15) << w.label;
    }
}

// The neighbour search lists walls of revolution in passes over the grains, a bit per wall
// (NeighbourList::list_walls): its lists are every wall whose distance is below the grain's
// radius plus the skin, ascending, against the distance grain by grain. 70 walls (two words of
// bits) about two axes, 3000 grains in a box around them.
TEST(RevolvedWall, TheSearchListsEveryWallWithinTheSkinInOrder) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<RevolvedWall> walls;
  for (int w = 0; w < 70; ++w) {
    const double ax = w % 2 == 0 ? 0.0 : 2e-3;
    walls.emplace_back(ax, 0.0, 5e-3 * u(rng), 1e-2 * u(rng), 5e-3 * u(rng), 1e-2 * u(rng),
                       std::to_string(w));
  }
  Particles<3> p;
  for (int i = 0; i < 3000; ++i)
    p.add(Vec<3>(-6e-3 + 1.4e-2 * u(rng), -1e-3 + 1.2e-2 * u(rng), -6e-3 + 1.2e-2 * u(rng)),
          Vec<3>::Zero(), kBeadR * (0.8 + 0.4 * u(rng)), kBeadM, kBeadI, i);
  const double skin = 1e-4;
  NeighbourList<3> lists(skin);
  lists.build(p, walls);
  std::size_t entries = 0, words_crossed = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::vector<std::uint32_t> expected;
    for (std::uint32_t w = 0; w < walls.size(); ++w) {
      const double cut = p.radius[i] + skin;
      if (walls[w].squared_distance(p.x[i]) < cut * cut) expected.push_back(w);
    }
    const std::vector<std::uint32_t> got(lists.wall_entry.begin() + lists.wall_begin[i],
                                         lists.wall_entry.begin() + lists.wall_begin[i + 1]);
    ASSERT_EQ(got, expected) << "grain " << i;
    entries += got.size();
    if (!got.empty() && got.front() < 64 && got.back() >= 64) ++words_crossed;
  }
  EXPECT_GT(entries, p.size()) << "the walls should pass through the box";
  EXPECT_GT(words_crossed, 10u) << "grains near walls of both words of bits";
}

// No gravity, Hertz elastic contacts softened 100x from 5e9 N m^-3/2, no friction: the grain
// hits the walls 17 times in 0.1 s. At t_c / 500 velocity Verlet keeps the energy to 1e-6 over
// them (at t_c / 50 it was 1.6e-5 after the 17 bounces: Verlet's error on a Hertz contact, which
// a flat wall has as well); the angular momentum about the axis is kept to rounding, since each
// contact force lies in the grain's meridian plane.
TEST(RevolvedWall, AnElasticGrainInAClosedTubeKeepsEnergyAndAxialAngularMomentum) {
  const double height = 10e-3;
  std::vector<RevolvedWall> tube{RevolvedWall::cylinder(0, 0, kTubeR, 0.0, height, "tube"),
                                 RevolvedWall::annulus(0, 0, 0.0, kTubeR, 0.0, "bottom"),
                                 RevolvedWall::annulus(0, 0, 0.0, kTubeR, height, "lid")};
  const HertzNormal law{5e7};
  SimulationConfig<3> cfg;
  const Vec<3> v0(0.7, 0.3, 0.5);
  cfg.dt_s = law.contact_time(kBeadM, v0.norm()) / 500;
  cfg.skin_m = 0.1 * kBeadR;
  Simulation<3, HertzNormal, NoTangential, RevolvedWall> sim(law, NoTangential{}, cfg, tube);
  sim.add_particle(Vec<3>(1.0e-3, 5e-3, -0.5e-3), v0, kBeadR, kBeadM, kBeadI, 0);
  sim.prime();
  const auto axial_l = [&] {
    const Vec<3>& x = sim.particles().x[0];
    const Vec<3>& v = sim.particles().v[0];
    return kBeadM * (x.z() * v.x() - x.x() * v.z());
  };
  const double l0 = axial_l(), e0 = 0.5 * kBeadM * v0.squaredNorm();
  int contacts = 0;
  bool touching = false;
  double farthest = 0;
  const auto steps = static_cast<std::int64_t>(0.1 / cfg.dt_s);
  for (std::int64_t k = 0; k < steps; k += 10) {
    sim.advance(10);
    const Vec<3>& x = sim.particles().x[0];
    farthest = std::max(farthest, radius_of(x));
    ASSERT_GT(x.y(), 0.0);
    ASSERT_LT(x.y(), height);
    const bool now = sim.contact_stats().wall_contacts > 0;
    contacts += now && !touching;
    touching = now;
  }
  EXPECT_GE(contacts, 15);
  EXPECT_LT(farthest, kTubeR);  // the centre never leaves the tube
  EXPECT_GT(farthest, kTubeR - kBeadR);
  const double e = 0.5 * kBeadM * sim.particles().v[0].squaredNorm();
  EXPECT_NEAR(e / e0, 1.0, 1e-6);
  EXPECT_NEAR(axial_l() / l0, 1.0, 1e-9);
}

// A grain falls onto the rim of a 1 mm-radius orifice with its centre 0.1 mm inside the rim: the
// rim pushes it along the line from the rim circle to its centre, up and towards the axis, within
// its meridian plane; it keeps its energy (elastic; t_c / 500 as above) and falls through.
TEST(RevolvedWall, AGrainOnTheOrificeRimIsPushedTowardsTheAxisAndFallsThrough) {
  const double r_in = 1.0e-3, phi = 0.8;
  std::vector<RevolvedWall> plate{RevolvedWall::annulus(0, 0, r_in, kTubeR, 0.0, "plate")};
  const HertzNormal law{5e7};
  SimulationConfig<3> cfg;
  cfg.gravity_m_s2 = Vec<3>(0, -9.8, 0);
  cfg.dt_s = law.contact_time(kBeadM, 0.5) / 500;
  cfg.skin_m = 0.1 * kBeadR;
  Simulation<3, HertzNormal, NoTangential, RevolvedWall> sim(law, NoTangential{}, cfg, plate);
  const double y0 = 3e-3;
  sim.add_particle(at(r_in - 0.1e-3, phi, y0), Vec<3>::Zero(), kBeadR, kBeadM, kBeadI, 0);
  sim.prime();
  const auto energy = [&] {
    const auto& p = sim.particles();
    return 0.5 * kBeadM * p.v[0].squaredNorm() + kBeadM * 9.8 * p.x[0].y();
  };
  const double e0 = energy();
  bool touched = false;
  while (sim.particles().x[0].y() > -2e-3 && sim.time() < 0.1) {
    sim.advance(20);
    touched |= sim.contact_stats().wall_contacts > 0;
  }
  ASSERT_TRUE(touched);
  ASSERT_LT(sim.particles().x[0].y(), -2e-3) << "the grain did not fall through the orifice";
  const Vec<3>& v = sim.particles().v[0];
  const Vec<3>& x = sim.particles().x[0];
  const Vec<3> radial(std::cos(phi), 0, std::sin(phi)), azimuthal(-std::sin(phi), 0, std::cos(phi));
  EXPECT_LT(v.dot(radial), -1e-3);            // towards the axis, m/s
  EXPECT_NEAR(v.dot(azimuthal), 0.0, 1e-12);  // in its meridian plane
  EXPECT_NEAR(x.dot(azimuthal), 0.0, 1e-12);  // m, rounding over the run's steps
  EXPECT_NEAR(energy() / e0, 1.0, 1e-6);
}

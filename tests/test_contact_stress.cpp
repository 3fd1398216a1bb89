// A static column under gravity, from the engine, coarse-grained: the compressive sigma_yy grows
// as the weight above, g * integral of rho from y to the top (vertical momentum balance with
// frictionless side walls), and with the wall contacts' term the balance holds down to within one
// kernel width of the floor. Paper law softened by f = 100 (physics.md 7), mu = 0.
#include <gtest/gtest.h>

#include <cmath>

#include "coarsegrain/fields.hpp"
#include "dem/channel.hpp"
#include "dem/simulation.hpp"

using namespace granflow;

TEST(ContactStress, StaticColumnCarriesItsWeight) {
  constexpr double kR = 1e-3, kF = 100, kG = 9.8;
  const double m = 4.0 / 3.0 * M_PI * kR * kR * kR * 3840;
  const KuwabaraKonoNormal law{5e9 / kF, 300 * std::pow(kF, -0.6)};
  const double w = 0.03, l = 0.2;
  const Channel<2> ch = build_channel<2>(w, l, 0.0, 0.0);
  SimulationConfig<2> cfg;
  cfg.dt_s = law.contact_time(0.5 * m, 1.0) / 50;
  cfg.gravity_m_s2 = Vec<2>(0, -kG);
  cfg.skin_m = 2e-4;
  Simulation<2, KuwabaraKonoNormal, NoTangential> sim(law, NoTangential{}, cfg, ch.walls);
  // Hexagonal rows, slightly polydisperse (no crystal): 14 grains a row, 40 rows.
  const double dx = 2.05e-3, dy = 1.85e-3;
  int id = 0;
  for (int row = 0; row < 40; ++row)
    for (int col = 0; col < 14; ++col) {
      const double r = kR * (0.9 + 0.1 * ((id * 7) % 11) / 10.0);
      const double x = 1.2e-3 + col * dx + (row % 2 ? 0.5 * dx : 0.0);
      const double mi = 4.0 / 3.0 * M_PI * r * r * r * 3840;
      sim.add_particle(Vec<2>(x, 1.1e-3 + row * dy), Vec<2>::Zero(), r, mi, 0.4 * mi * r * r, id++);
    }
  sim.prime();
  const int settle = static_cast<int>(0.4 / cfg.dt_s);
  for (int k = 0; k < settle; ++k) sim.step();
  // Five frames, with every contact, 2000 steps (40 contact times) apart: the column still
  // rings faintly, and a shorter window left its stress a few % off the weight near the top.
  std::vector<cg::Frame> frames;
  for (int f = 0; f < 5; ++f) {
    for (int k = 0; k < 2000; ++k) sim.step();
    cg::Frame fr;
    fr.dim = 2;
    fr.time_s = sim.time();
    const auto& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      fr.x.insert(fr.x.end(), {p.x[i].x(), p.x[i].y()});
      fr.v.insert(fr.v.end(), {p.v[i].x(), p.v[i].y()});
      fr.radius.push_back(p.radius[i]);
      fr.mass.push_back(1 / p.inv_mass[i]);
      fr.id.push_back(p.id[i]);
    }
    fr.has_contacts = true;
    for (const auto& c : sim.contacts()) {
      std::size_t i = 0;
      while (p.id[i] != c.id) ++i;
      fr.contact_centre.insert(fr.contact_centre.end(), {p.x[i].x(), p.x[i].y()});
      fr.contact_force.insert(fr.contact_force.end(), {c.force.x(), c.force.y()});
      fr.contact_branch.insert(fr.contact_branch.end(), {c.branch.x(), c.branch.y()});
      fr.contact_wall.push_back(c.other < 0 ? 1 : 0);
    }
    frames.push_back(fr);
  }
  ASSERT_LT(std::sqrt(2 * sim.kinetic_energy() / (560 * m)), 1e-3);  // at rest
  cg::MemoryTrajectory traj(frames);
  cg::Grid g;
  g.dim = 2;
  g.lo = {0, 0, 0};
  g.hi = {w, 0.1, 0};
  g.n = {60, 200, 1};
  cg::CgOptions o;
  o.resolve = {false, true, false};  // profiles along y, averaged over x
  o.blocks = 5;
  const double width = 1e-3;
  const cg::CgResult r = cg::coarse_grain(traj, g, cg::Kernel::make("gaussian", width, 2), o);
  ASSERT_FALSE(r.mean.stress.empty());
  const int ny = r.grid.n[1];
  const double h = r.grid.h(1);
  // Weight above y from the coarse-grained density, integrated from the top down.
  std::vector<double> weight(ny, 0.0);
  double acc = 0;
  for (int j = ny - 1; j >= 0; --j) {
    acc += r.mean.mass_density[j] * kG * h;
    weight[j] = acc - 0.5 * r.mean.mass_density[j] * kG * h;
  }
  double top = 0;
  for (std::size_t i = 0; i < sim.particles().size(); ++i)
    top = std::max(top, sim.particles().x[i].y());
  // The wall's force density above y (it sits within a kernel width of the floor).
  std::vector<double> wall_above(ny, 0.0);
  acc = 0;
  for (int j = ny - 1; j >= 0; --j) {
    acc += r.mean.wall_force_density[j * 2 + 1] * h;
    wall_above[j] = acc - 0.5 * r.mean.wall_force_density[j * 2 + 1] * h;
  }
  int interior = 0, near_floor = 0;
  for (int j = 0; j < ny; ++j) {
    const double y = r.grid.coord(1, j);
    if (y > top - 5 * width) continue;
    const double syy = r.mean.stress[j * 4 + 3];
    if (y >= 3 * width) {
      // Away from the floor: sigma_yy = weight above, within 3%.
      EXPECT_NEAR(syy / weight[j], 1.0, 0.03) << "y = " << y;
      ++interior;
    } else {
      // Within the kernel's reach of the floor the wall term closes the balance:
      // sigma_yy + integral of t_y above = weight above (Weinhart et al. 2012).
      EXPECT_NEAR((syy + wall_above[j]) / weight[j], 1.0, 0.03) << "y = " << y;
      ++near_floor;
    }
  }
  EXPECT_GT(interior, 100);
  EXPECT_GE(near_floor, 5);
  // Compressive and growing with depth.
  EXPECT_GT(r.mean.stress[static_cast<std::size_t>(0.01 / h) * 4 + 3],
            r.mean.stress[static_cast<std::size_t>(0.05 / h) * 4 + 3]);
  EXPECT_GT(r.mean.stress[static_cast<std::size_t>(0.05 / h) * 4 + 3], 0);
}

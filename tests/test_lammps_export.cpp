// The LAMMPS deck's numbers and refusals (apps/lammps_export.cpp) and the dump sidecar
// (coarsegrain/dump_sidecar.cpp). The deck run by LAMMPS itself: tests/check_lammps_export.py.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "apps/lammps_export.hpp"
#include "coarsegrain/dump_sidecar.hpp"
#include "coarsegrain/frame.hpp"
#include "dem/scene.hpp"

using namespace granflow;

namespace {

Scene paper(std::vector<std::string> sets = {}) {
  return load_scene(std::string(GRANFLOW_SOURCE_DIR) + "/data/scenes/huang2006.ini", sets);
}

// The words after `key` on the deck's line that starts with `start`.
std::vector<double> numbers_after(const std::string& deck, const std::string& start,
                                  const std::string& key, int count) {
  std::istringstream in(deck);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(start, 0) != 0) continue;
    std::istringstream words(line.substr(line.find(key) + key.size()));
    std::vector<double> v(count);
    for (auto& x : v) words >> x;
    return v;
  }
  ADD_FAILURE() << "no line starting '" << start << "'";
  return std::vector<double>(count, NAN);
}

}  // namespace

TEST(LammpsExport, MeanSqrtOverlapOfAHertzCollisionMatchesItsIntegral) {
  // The closed form (a Beta-function ratio) against the time average itself, integrated
  // numerically: dt ~ dx / sqrt(1 - x^5/2), x = xi / xi_max; x = 1 - u^2 removes the end-point
  // singularity, so the midpoint rule converges fast.
  const int n = 4000;
  double num_sum = 0, den_sum = 0;
  for (int k = 0; k < n; ++k) {
    const double u = (k + 0.5) / n, x = 1 - u * u;
    const double w = 2 * u / std::sqrt(1 - std::pow(x, 2.5));
    num_sum += w * std::sqrt(x);
    den_sum += w;
  }
  EXPECT_NEAR(app::hertz_mean_sqrt_overlap_fraction(), num_sum / den_sum, 1e-6);
}

TEST(LammpsExport, PaperLawMapsToTheCoefficientsCheckedWithLammps) {
  // physics.md 7, checked against LAMMPS's own restitution and contact times: grain-grain
  // kL = 2.23607e11 Pa, eta0 = 1.66817e9 1/(m s); wall 1.58114e11 Pa, 5.89785e8 1/(m s).
  // Tolerance 3e-5: those six digits were cut, not rounded, from a mass of 1.6085e-5 kg.
  const app::LammpsDeck d = app::make_lammps_deck(paper(), 1.0);
  const auto pair = numbers_after(d.input, "pair_coeff", "hertz", 2);
  EXPECT_NEAR(pair[0] / 2.23607e11, 1, 3e-5);
  EXPECT_NEAR(pair[1] / 1.66817e9, 1, 3e-5);
  const auto wall = numbers_after(d.input, "fix             side_walls", "hertz", 2);
  EXPECT_NEAR(wall[0] / 1.58114e11, 1, 3e-5);
  EXPECT_NEAR(wall[1] / 5.89785e8, 1, 3e-5);
}

TEST(LammpsExport, SofteningScalesTheCoefficientsAsTheSceneDoes) {
  // k_n / f and kappa_n f^(-3/5) (physics.md 7) carry straight into kL and eta0.
  const double f = 100;
  const app::LammpsDeck stiff = app::make_lammps_deck(paper(), 1.0);
  const app::LammpsDeck soft = app::make_lammps_deck(paper({"contact.stiffness_scale=100"}), 1.0);
  const auto a = numbers_after(stiff.input, "pair_coeff", "hertz", 2);
  const auto b = numbers_after(soft.input, "pair_coeff", "hertz", 2);
  EXPECT_NEAR(b[0] / a[0], 1 / f, 1e-8);
  EXPECT_NEAR(b[1] / a[1], std::pow(f, -0.6), 1e-8);
}

TEST(LammpsExport, InsertionTimingAndTheNotedDifferences) {
  const app::LammpsDeck d = app::make_lammps_deck(paper({"contact.stiffness_scale=100"}), 1.0);
  // One grain every M steps: the achieved rate is within one step of the scene's 3000 /s.
  const double rate = 1 / (static_cast<double>(d.insert_every_steps) * d.dt_s);
  EXPECT_LT(std::abs(rate - 3000), 3000.0 / static_cast<double>(d.insert_every_steps));
  EXPECT_NE(d.input.find("vy 0 0 mol grain"), std::string::npos) << "v0 = 0 is written as 0";
  auto noted = [&](const std::string& what) {
    for (const auto& line : d.differences)
      if (line.find(what) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(noted("fixed-N mode")) << "the paper's scene has inflow.fixed_n = 800";
  EXPECT_TRUE(noted("constant kappa_t"));
  const app::LammpsDeck no_fixed =
      app::make_lammps_deck(paper({"inflow.fixed_n=0", "inflow.speed_m_s=2"}), 1.0);
  for (const auto& line : no_fixed.differences)
    EXPECT_EQ(line.find("fixed-N"), std::string::npos) << line;
  EXPECT_NE(no_fixed.input.find("vy -2 -2 mol grain"), std::string::npos);
}

TEST(LammpsExport, WhatLammpsCannotExpressIsRefusedNamingTheKey) {
  auto refused = [](std::vector<std::string> sets, const std::string& key) {
    try {
      (void)app::make_lammps_deck(paper(sets), 1.0);
      ADD_FAILURE() << "accepted " << sets.front();
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  refused({"particles.radius_distribution=uniform", "particles.radius_min_m=0.0009",
           "particles.radius_max_m=0.0011"},
          "particles.radius_distribution");
  refused({"contact.normal_law=linear"}, "contact.normal_law");
  refused({"contact.tangential_law=cundall_strack"}, "contact.tangential_law");
  refused({"contact.normal_law=hertz"}, "contact.tangential_law");
  EXPECT_NO_THROW(app::make_lammps_deck(
      paper({"contact.normal_law=hertz", "contact.tangential_law=none"}), 1.0));
  EXPECT_THROW(app::make_lammps_deck(paper(), 0.0), SceneError);
}

TEST(LammpsExport, ThreeDimensionalDeckHasFrontAndBackWallsAndAFullBox) {
  const app::LammpsDeck d =
      app::make_lammps_deck(paper({"scene.dimension=3", "channel.depth_m=0.01"}), 1.0);
  EXPECT_NE(d.input.find("dimension       3"), std::string::npos);
  EXPECT_NE(d.input.find("zplane 0 0.01"), std::string::npos);
  EXPECT_EQ(d.input.find("enforce2d"), std::string::npos);
  EXPECT_NE(d.input.find("vz 0 0 mol grain"), std::string::npos);
}

TEST(DumpSidecar, RoundTripsExactlyAndNamesTheLineOfABadEntry) {
  const std::string dir = testing::TempDir() + "sidecar_test";
  std::filesystem::create_directories(dir);
  const std::string dump = dir + "/run.lammpstrj";
  cg::DumpSidecar s;
  s.channel.dimension = 2;
  s.channel.width_m = 0.06;
  s.channel.height_m = 0.3;
  s.channel.exit_lo_x_m = 0.021;
  s.channel.exit_hi_x_m = 0.039;
  s.timestep_s = 4.1139124335349087e-07;
  std::ofstream(cg::sidecar_path(dump)) << cg::sidecar_text(s);
  const auto back = cg::read_sidecar(dump);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->timestep_s, s.timestep_s);
  EXPECT_EQ(back->channel.exit_lo_x_m, s.channel.exit_lo_x_m);
  EXPECT_EQ(back->channel.exit_hi_x_m, s.channel.exit_hi_x_m);
  EXPECT_EQ(back->channel.width_m, s.channel.width_m);

  std::string text = cg::sidecar_text(s);
  text.replace(text.find("timestep_s = "), 13, "timestep_s = fast");
  std::ofstream(cg::sidecar_path(dump)) << text;
  try {
    (void)cg::read_sidecar(dump);
    ADD_FAILURE() << "a bad time step was accepted";
  } catch (const cg::TrajectoryError& e) {
    EXPECT_NE(std::string(e.what()).find(".granflow:10: timestep_s"), std::string::npos)
        << e.what();
  }
  std::ofstream(cg::sidecar_path(dump)) << "channel_dimension = 2\n";
  EXPECT_THROW((void)cg::read_sidecar(dump), cg::TrajectoryError);  // entries missing
  std::filesystem::remove(cg::sidecar_path(dump));
  EXPECT_FALSE(cg::read_sidecar(dump).has_value());
}

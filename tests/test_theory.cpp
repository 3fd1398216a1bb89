// Theory module: fits recover known parameters (exactly from exact data, within their reported
// errors at the nominal 68% rate from noisy data), refuse what they cannot determine, and the
// pile-height model matches its closed form; d_c from the root finder agrees with a direct scan.
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gtest/gtest.h>

#include <cmath>

#include "theory/beverloo.hpp"
#include "theory/hou_scaling.hpp"
#include "theory/pile_model.hpp"
#include "theory/table.hpp"

using namespace granflow::theory;

namespace {
constexpr double kD = 2e-3;  // grain diameter, m
// 2D number-rate prefactor: n sqrt(g), n = 0.82 / (pi d^2 / 4) (physics.md 0 sanity checks).
const double kA = 0.82 / (M_PI * kD * kD / 4) * std::sqrt(9.8);

DischargeSetup setup2d(bool free = false) {
  DischargeSetup s;
  s.dimension = 2;
  s.grain_diameter_m = kD;
  s.prefactor = kA;
  s.free_exponent = free;
  return s;
}

std::vector<double> exits() {
  std::vector<double> x;
  for (int k = 0; k < 10; ++k) x.push_back(6e-3 + k * 2.5e-3);
  return x;
}
}  // namespace

TEST(Beverloo, ExactDataGiveParametersTo1e8) {
  for (int dim : {2, 3}) {
    DischargeSetup s = setup2d();
    s.dimension = dim;
    const double c = dim == 2 ? 1.03 : 0.58, k = 1.4;
    std::vector<double> q;
    for (double d : exits()) q.push_back(c * kA * std::pow(d - k * kD, beverloo_exponent(dim)));
    const FitResult r = fit_beverloo(s, exits(), q);
    EXPECT_NEAR(r.values[0] / c, 1.0, 1e-8) << "dim " << dim;
    EXPECT_NEAR(r.values[1] / k, 1.0, 1e-8) << "dim " << dim;
    EXPECT_LT(r.chi2_per_dof, 1e-12);
  }
  // Free exponent.
  std::vector<double> q;
  for (double d : exits()) q.push_back(0.9 * kA * std::pow(d - 1.2 * kD, 1.7));
  const FitResult r = fit_beverloo(setup2d(true), exits(), q);
  EXPECT_NEAR(r.values[2], 1.7, 1e-8);
  EXPECT_NEAR(r.values[1], 1.2, 1e-7);
}

TEST(Beverloo, OneSigmaCoverageIsAbout68Percent) {
  // 400 noisy data sets (2% Gaussian noise, weighted fit): the true C lies within the reported
  // 1-sigma error in 68.3% of them; 3 binomial standard deviations give [0.614, 0.752].
  gsl_rng* rng = gsl_rng_alloc(gsl_rng_mt19937);
  const double c = 1.03, k = 1.4;
  int hit_c = 0, hit_k = 0;
  const int sets = 400;
  for (int s = 0; s < sets; ++s) {
    gsl_rng_set(rng, 1000 + s);
    std::vector<double> q, sig;
    for (double d : exits()) {
      const double truth = c * kA * std::pow(d - k * kD, 1.5);
      sig.push_back(0.02 * truth);
      q.push_back(truth + gsl_ran_gaussian(rng, 0.02 * truth));
    }
    const FitResult r = fit_beverloo(setup2d(), exits(), q, sig);
    hit_c += std::abs(r.values[0] - c) < r.errors[0];
    hit_k += std::abs(r.values[1] - k) < r.errors[1];
  }
  gsl_rng_free(rng);
  EXPECT_NEAR(hit_c / double(sets), 0.683, 0.069);
  EXPECT_NEAR(hit_k / double(sets), 0.683, 0.069);
}

TEST(Beverloo, RefusesWhatItCannotDetermine) {
  std::vector<double> x{0.01, 0.02}, q{100, 300};
  EXPECT_THROW(fit_beverloo(setup2d(), x, q), FitRefused);  // 2 points, 2 parameters
  x = {0.01, 0.01, 0.01};
  q = {100, 110, 105};
  EXPECT_THROW(fit_beverloo(setup2d(), x, q), FitRefused);  // one exit size
  x = {0.01, 0.02, 0.03};
  q = {100, -1, 300};
  try {
    fit_beverloo(setup2d(), x, q);
    FAIL();
  } catch (const FitRefused& e) {
    EXPECT_NE(std::string(e.what()).find("row 2"), std::string::npos) << e.what();
  }
  // A point below the dead zone k d = 3 mm that still flows (a small-orifice effect Beverloo
  // does not describe): the fit keeps k d above it and says so.
  std::vector<double> xs{6e-3, 1e-2, 1.4e-2, 1.8e-2, 2.2e-2, 2.6e-2}, qs;
  for (double d : xs) qs.push_back(kA * std::pow(d - 1.5 * kD, 1.5));
  xs.push_back(2.9e-3);
  qs.push_back(20.0);
  EXPECT_THROW(fit_beverloo(setup2d(), xs, qs), FitRefused);
}

TEST(Mankoc, ExactData) {
  std::vector<double> q;
  for (double d : exits()) {
    const double gap = d - kD;
    q.push_back(0.95 * kA * std::pow(gap, 1.5) * (1 - 0.5 * std::exp(-0.07 * gap / kD)));
  }
  const FitResult r = fit_mankoc(setup2d(), exits(), q);
  EXPECT_NEAR(r.values[0], 0.95, 1e-7);
  EXPECT_NEAR(r.values[1], 0.07, 1e-7);
  // Model comparison on the same data: Mankoc fits its own data better than Beverloo.
  const FitResult b = fit_beverloo(setup2d(), exits(), q);
  EXPECT_LT(r.aic, b.aic);
  EXPECT_LT(r.loo_rms, b.loo_rms);
}

TEST(Hou, PowerLawCollapse) {
  std::vector<HouPoint> pts;
  for (double w : {0.04, 0.06, 0.1})
    for (double d : {1e-3, 2e-3})
      for (double e : {0.2, 0.3, 0.4, 0.5}) {
        const double exit = e * w;
        pts.push_back({exit, d, w, 800 * std::pow(hou_lambda(exit, d, w), 0.8)});
      }
  const CollapseResult r = fit_hou("power", pts);
  EXPECT_NEAR(r.fit.values[0], 800, 1e-6);
  EXPECT_NEAR(r.fit.values[1], 0.8, 1e-10);
  EXPECT_LT(r.rms_relative, 1e-10);
  EXPECT_EQ(r.group_rms_relative.size(), 6u);
  // Data that depend on D/d alone do not collapse on lambda.
  for (auto& p : pts) p.critical_rate = 100 * p.exit_m / p.grain_m;
  EXPECT_GT(fit_hou("power", pts).rms_relative, 0.05);
  EXPECT_THROW(hou_model("cubic"), FitRefused);
}

TEST(PileModel, MaximumMatchesClosedForm) {
  // sigma = 0, no speed floor: Q = n_sat (1 - e^{-h/h_n}) D a v e^{-h/h_u}, maximal at
  // h* = h_n ln(1 + h_u/h_n) with Q_max = D n_sat a v h_u/(h_n + h_u) e^{-h*/h_u}.
  PileParameters p;
  p.c = 0;
  p.s = 0;
  p.sigma_floor_m_s = 0;
  const double exit = 0.018, v = 3.0;
  const FluxMaximum m = max_dilute_flux(p, exit, v);
  const double hs = p.h_n_m * std::log(1 + p.h_u_m / p.h_n_m);
  const double qmax =
      exit * p.n_sat_per_m2 * p.a * v * p.h_u_m / (p.h_n_m + p.h_u_m) * std::exp(-hs / p.h_u_m);
  EXPECT_NEAR(m.h_at_max_m / hs, 1.0, 1e-6);
  EXPECT_NEAR(m.q_max_per_s / qmax, 1.0, 1e-10);
  // Effusion flux at u = 0 reduces to n D sqrt(T / 2 pi) (physics.md 4).
  EXPECT_NEAR(effusion_flux(1e5, 0.01, 0.0, 0.5), 1e5 * 0.01 * 0.5 / std::sqrt(2 * M_PI), 1e-9);
}

TEST(PileModel, CriticalSizeRootMatchesScanAndFallsWithSpeed) {
  const PileParameters p;
  const double inflow = 3000;
  double previous = 1.0;
  for (double v : {2.42, 3.14, 4.68}) {  // arrival speeds for v0 = 0, 2, 4 m/s (physics.md 0)
    const double dc = critical_exit_size(p, inflow, v, 2.5e-3, 0.05);
    // Direct scan on a 1 um grid.
    double scan = -1;
    for (double d = 2.5e-3; d < 0.05; d += 1e-6)
      if (max_dilute_flux(p, d, v).q_max_per_s >= inflow) {
        scan = d;
        break;
      }
    EXPECT_NEAR(dc, scan, 1.5e-6) << "v = " << v;
    EXPECT_LT(dc, previous) << "d_c must fall as the arrival speed grows";
    previous = dc;
  }
  EXPECT_THROW(critical_exit_size(p, 1e9, 3.0, 2.5e-3, 0.05), std::domain_error);
}

TEST(Table, ErrorsNameRowAndColumn) {
  const Table t = parse_csv("# comment\nD_m, Q\n0.01, 100\n0.02, 300\n", "t.csv");
  EXPECT_EQ(t.rows(), 2u);
  EXPECT_DOUBLE_EQ(t.column("Q")[1], 300);
  try {
    t.column("sigma");
    FAIL();
  } catch (const TableError& e) {
    EXPECT_NE(std::string(e.what()).find("D_m, Q"), std::string::npos) << e.what();
  }
  try {
    parse_csv("D_m,Q\n0.01,100\n0.02,abc\n", "t.csv");
    FAIL();
  } catch (const TableError& e) {
    EXPECT_NE(std::string(e.what()).find("row 3, column 'Q'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_csv("D_m,Q\n0.01,nan\n"), TableError);
  EXPECT_THROW(parse_csv("D_m,Q\n0.01\n"), TableError);
}

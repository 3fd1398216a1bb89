// Theory module: fits recover known parameters (exactly from exact data, within their reported
// errors at the nominal 68% rate from noisy data), refuse what they cannot determine, and the
// pile-height model matches its closed form; d_c from the root finder agrees with a direct scan.
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "theory/beverloo.hpp"
#include "theory/expression.hpp"
#include "theory/hou_scaling.hpp"
#include "theory/pile_calibration.hpp"
#include "theory/pile_exits.hpp"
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
    EXPECT_NE(std::string(e.what()).find("data row 2"), std::string::npos) << e.what();
  }
  // A point below the dead zone k d = 3 mm that still flows (a small-orifice effect Beverloo
  // does not describe): the fit keeps k d above it and says so.
  std::vector<double> xs{6e-3, 1e-2, 1.4e-2, 1.8e-2, 2.2e-2, 2.6e-2}, qs;
  for (double d : xs) qs.push_back(kA * std::pow(d - 1.5 * kD, 1.5));
  xs.push_back(2.9e-3);
  qs.push_back(20.0);
  EXPECT_THROW(fit_beverloo(setup2d(), xs, qs), FitRefused);
}

TEST(Janda, ExactDataAndRefusal) {
  // Exact data from the Janda form (C = 0.9, alpha1 = 0.6, alpha2 = 3 d): parameters to 1e-7;
  // Janda beats Beverloo on its own data; three points are refused.
  std::vector<double> q;
  for (double d : exits())
    q.push_back(0.9 * kA * std::pow(d, 1.5) * (1 - 0.6 * std::exp(-d / (2 * 3 * kD))));
  const FitResult r = fit_janda(setup2d(), exits(), q);
  EXPECT_NEAR(r.values[0], 0.9, 1e-7);
  EXPECT_NEAR(r.values[1], 0.6, 1e-7);
  EXPECT_NEAR(r.values[2] / (3 * kD), 1.0, 1e-7);
  EXPECT_LT(r.aic, fit_beverloo(setup2d(), exits(), q).aic);
  const std::vector<double> x = exits(), three(x.begin(), x.begin() + 3);
  EXPECT_THROW(fit_janda(setup2d(), three, std::vector<double>(q.begin(), q.begin() + 3)),
               FitRefused);
  // A pure power law with 1% errors: alpha1 comes out as 0 within its error and alpha2 with
  // it is undetermined, so the fit is refused, not reported.
  std::vector<double> qp, sp;
  for (double d : x) {
    qp.push_back(0.9 * kA * std::pow(d, 1.5));
    sp.push_back(0.01 * qp.back());
  }
  EXPECT_THROW(fit_janda(setup2d(), x, qp, sp), FitRefused);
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

TEST(Hou, UserFormRecoversItsParameters) {
  // Exact data from Q_c = a lambda^b / (1 + lambda / l0), the user's form as text.
  const double a = 900, b = 1.2, l0 = 4;
  std::vector<HouPoint> pts;
  for (double w : {0.04, 0.06, 0.1})
    for (double e : {0.15, 0.25, 0.35, 0.45, 0.55}) {
      const double exit = e * w, l = hou_lambda(exit, 2e-3, w);
      pts.push_back({exit, 2e-3, w, a * std::pow(l, b) / (1 + l / l0)});
    }
  const std::string form = "a * lambda^b / (1 + lambda / l0)";
  const CollapseResult r = fit_hou(form, pts, {{"a", 500}, {"b", 1}, {"l0", 2}});
  ASSERT_EQ(r.fit.names, (std::vector<std::string>{"a", "b", "l0"}));
  EXPECT_NEAR(r.fit.values[0] / a, 1, 1e-7);
  EXPECT_NEAR(r.fit.values[1] / b, 1, 1e-7);
  EXPECT_NEAR(r.fit.values[2] / l0, 1, 1e-7);
  EXPECT_LT(r.rms_relative, 1e-8);
  // A start value for a name the form does not have, and a malformed form, are refused.
  EXPECT_THROW(fit_hou(form, pts, {{"c", 1}}), FitRefused);
  EXPECT_THROW(hou_model("a * lambda^"), FitRefused);
}

TEST(Expression, ArithmeticPrecedenceAndErrors) {
  const Expression e("-x^2 + 2^3^2 / y - pow(x, 0.5) * exp(log(3)) + sqrt(abs(-16)) + k",
                     {"x", "y"});
  ASSERT_EQ(e.parameters(), std::vector<std::string>{"k"});
  const double x = 4, y = 8, k = 0.25;
  EXPECT_NEAR(e({x, y, k}), -16 + 512 / 8.0 - 2 * 3 + 4 + 0.25, 1e-12);
  EXPECT_TRUE(e.uses(0));
  EXPECT_EQ(Expression("tanh(0.5) * (1 - 2) - -3", {})({}), std::tanh(0.5) * (1 - 2) + 3);
  for (const char* bad : {"1 +", "(1 + 2", "2 * * 3", "exp 3", "pow(1)", "3 $ 4"})
    EXPECT_THROW(Expression(bad, {}), ExpressionError) << bad;
  try {
    Expression("1 + (2 * ", {});
  } catch (const ExpressionError& err) {
    EXPECT_NE(std::string(err.what()).find("position"), std::string::npos) << err.what();
  }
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

// Through a circular orifice (3D) the flux is n pi D^2/4 times the one-way flux of the normal
// velocity component: against a midpoint quadrature of n A int_0^inf w N(w; u, sigma) dw.
// With the floor alone (no arrival speed, no spread, a full exit), Q = n_sat pi D^2/4 sqrt(c g D)
// grows as D^{5/2}, 3D Beverloo's exponent, and d_c is its closed-form inverse.
TEST(PileModel, ThroughACircularOrificeTheFluxIsTheAreaTimesTheOneWayFlux) {
  const double n = 4.4e9, D = 4.5e-3, u = 0.7, sigma = 0.4, area = M_PI * D * D / 4;
  EXPECT_DOUBLE_EQ(exit_measure(3, D), area);
  EXPECT_DOUBLE_EQ(exit_measure(2, D), D);
  EXPECT_THROW(exit_measure(1, D), std::invalid_argument);
  double one_way = 0;
  const int steps = 200000;
  const double top = u + 12 * sigma, dw = top / steps;
  for (int k = 0; k < steps; ++k) {
    const double w = (k + 0.5) * dw, z = (w - u) / sigma;
    one_way += w * std::exp(-0.5 * z * z) / (sigma * std::sqrt(2 * M_PI)) * dw;
  }
  EXPECT_NEAR(effusion_flux(n, area, u, sigma) / (n * area * one_way), 1.0, 1e-8);

  PileParameters p;
  p.dimension = 3;
  p.n_sat_per_m2 = n;
  p.h_n_m = 1e-9;  // saturated at every pile height sampled
  p.a = 0;
  p.s = 0;
  p.sigma_floor_m_s = 0;
  p.c = 0.5;
  const double h = 0.01;
  EXPECT_NEAR(dilute_flux(p, h, D, 0.0) / (n * area * std::sqrt(p.c * p.g_m_s2 * D)), 1.0, 1e-12);
  const double inflow = 2e4;  // grains/s: d_c = 5.8 mm, inside the experiment's 7 mm tube
  const double closed = std::pow(4 * inflow / (M_PI * n * std::sqrt(p.c * p.g_m_s2)), 0.4);
  EXPECT_NEAR(critical_exit_size(p, inflow, 0.0, 1e-3, 7e-3) / closed, 1.0, 1e-6);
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

namespace {
// Calibration samples from known laws at 40 pile heights in [0, 30 mm], with relative Gaussian
// noise `noise` on n, u and sigma (0: exact).
std::vector<PileSample> pile_samples(const PileParameters& p, double exit, double v, double noise,
                                     unsigned long seed) {
  gsl_rng* r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, seed);
  std::vector<PileSample> out;
  for (int k = 0; k < 40; ++k) {
    const double h = 30e-3 * k / 39.0;
    const PileState st = pile_state(p, h, exit, v);
    auto noisy = [&](double x) { return x * (1 + noise * gsl_ran_ugaussian(r)); };
    out.push_back({h, noisy(st.n_per_m2), noisy(st.u_m_s), noisy(st.sigma_m_s)});
  }
  gsl_rng_free(r);
  return out;
}
PileParameters known_pile() {
  PileParameters p;
  p.n_sat_per_m2 = 2.0e5;
  p.h_n_m = 5e-3;
  p.a = 0.8;
  p.h_u_m = 8e-3;
  p.c = 0.6;
  p.s = 0.25;
  p.h_s_m = 7e-3;
  p.sigma_floor_m_s = 0.05;
  return p;
}
}  // namespace

TEST(PileCalibration, ExactSamplesGiveTheLawsBack) {
  const PileParameters p = known_pile();
  const double exit = 0.018, v = 2.42;
  PileParameters start;                  // the defaults, away from the truth
  const PileFitOptions frames{0.0, 10};  // 40 samples, one per height: fit them directly
  const PileCalibration c =
      calibrate_pile(pile_samples(p, exit, v, 0.0, 1), exit, v, start, frames);
  EXPECT_EQ(c.bins, 0u);
  const PileParameters& q = c.parameters;
  for (auto [got, want] : {std::pair{q.n_sat_per_m2, p.n_sat_per_m2},
                           {q.h_n_m, p.h_n_m},
                           {q.a, p.a},
                           {q.h_u_m, p.h_u_m},
                           {q.c, p.c},
                           {q.s, p.s},
                           {q.h_s_m, p.h_s_m},
                           {q.sigma_floor_m_s, p.sigma_floor_m_s}})
    EXPECT_NEAR(got / want, 1.0, 1e-7);
  // With the collisional slowing of the floor (h_d = 30 mm) the four-parameter speed law is
  // the form chosen, and its parameters come back too.
  PileParameters slowed = p;
  slowed.h_d_m = 0.03;
  const PileCalibration cs =
      calibrate_pile(pile_samples(slowed, exit, v, 0.0, 1), exit, v, start, frames);
  EXPECT_EQ(cs.speed.values.size(), 4u);
  EXPECT_NEAR(cs.parameters.h_d_m / slowed.h_d_m, 1.0, 1e-6);
  EXPECT_NEAR(cs.parameters.a / slowed.a, 1.0, 1e-6);
  EXPECT_NEAR(cs.parameters.c / slowed.c, 1.0, 1e-6);
  // A floor that builds up in a shallow pile and slows in a deep one, with no arrival-speed
  // memory: the rise form is chosen (from several start points) and returns its parameters.
  PileParameters risen = p;
  risen.a = 0;
  risen.b = 0.6;
  risen.h_r_m = 8e-3;
  risen.h_d_m = 0.03;
  const PileCalibration cr =
      calibrate_pile(pile_samples(risen, exit, v, 0.0, 1), exit, v, start, frames);
  EXPECT_EQ(cr.speed.names, (std::vector<std::string>{"u_floor_m_s", "b", "h_r_m", "h_d_m"}));
  EXPECT_NEAR(cr.parameters.b / risen.b, 1.0, 1e-6);
  EXPECT_NEAR(cr.parameters.h_r_m / risen.h_r_m, 1.0, 1e-6);
  EXPECT_NEAR(cr.parameters.h_d_m / risen.h_d_m, 1.0, 1e-6);
  EXPECT_NEAR(cr.parameters.c / risen.c, 1.0, 1e-6);
  // At v = 0 only the floors are determined; the decay parameters keep the given values.
  const PileCalibration z =
      calibrate_pile(pile_samples(p, exit, 0.0, 0.0, 1), exit, 0.0, start, frames);
  EXPECT_NEAR(z.parameters.c / p.c, 1.0, 1e-9);
  EXPECT_NEAR(z.parameters.sigma_floor_m_s / p.sigma_floor_m_s, 1.0, 1e-9);
  EXPECT_EQ(z.parameters.h_u_m, start.h_u_m);
  EXPECT_EQ(z.speed.values.size(), 1u);
}

namespace {
// The known pile with the pile-driven drift in place of the arrival-speed memory.
PileParameters drift_pile() {
  PileParameters p = known_pile();
  p.a = 0;
  p.c = 0;
  p.a_p = 1.7;
  p.h_p_m = 22e-3;
  return p;
}
}  // namespace

// The pile-driven drift, the one u law here that rises and then falls, as the engine's exits
// show (data/results/pile_calibration): exact samples give it back, alone and over a floor.
TEST(PileCalibration, PileDrivenDriftComesBack) {
  const double exit = 0.018, v = 3.14;
  const PileParameters p = drift_pile();
  std::vector<PileSample> samples;
  for (int k = 1; k <= 60; ++k) {
    const double h = 60e-3 * k / 60.0;
    const PileState st = pile_state(p, h, exit, v);
    samples.push_back({h, st.n_per_m2, st.u_m_s, st.sigma_m_s});
  }
  const PileFitOptions frames{0.0, 10};
  const PileCalibration c = calibrate_pile(samples, exit, v, PileParameters{}, frames);
  EXPECT_EQ(c.speed.names, (std::vector<std::string>{"a_p", "h_p_m"}));
  EXPECT_NEAR(c.parameters.a_p / p.a_p, 1.0, 1e-7);
  EXPECT_NEAR(c.parameters.h_p_m / p.h_p_m, 1.0, 1e-7);
  EXPECT_EQ(c.parameters.c, 0.0);
  // The model's maximum follows: Q_max of the calibrated laws equals the truth's.
  EXPECT_NEAR(
      max_dilute_flux(c.parameters, exit, v).q_max_per_s / max_dilute_flux(p, exit, v).q_max_per_s,
      1.0, 1e-6);
  PileParameters floored = p;
  floored.c = 0.3;
  for (auto& s : samples) s.u_m_s = pile_state(floored, s.h_m, exit, v).u_m_s;
  const PileCalibration f = calibrate_pile(samples, exit, v, PileParameters{}, frames);
  EXPECT_EQ(f.speed.names, (std::vector<std::string>{"a_p", "h_p_m", "u_floor_m_s"}));
  EXPECT_NEAR(f.parameters.a_p / floored.a_p, 1.0, 1e-6);
  EXPECT_NEAR(f.parameters.c / floored.c, 1.0, 1e-6);
  // Every other u form sets the drift absent.
  const PileCalibration m =
      calibrate_pile(pile_samples(known_pile(), exit, v, 0.0, 1), exit, v, floored, frames);
  EXPECT_EQ(m.parameters.a_p, 0.0);
}

// Binned calibration (the default): frames crowded at a few heights, as a run's steady state
// crowds them, with independent 10% noise on u. The bin means carry standard errors that are
// right, so chi^2/dof comes out near 1 and the truth lies within the reported errors; bins with
// too few frames are left out.
TEST(PileCalibration, BinMeansWeightedByTheirErrors) {
  const double exit = 0.018, v = 3.14;
  const PileParameters p = drift_pile();
  gsl_rng* r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, 5);
  std::vector<PileSample> samples;
  for (int k = 0; k < 6000; ++k) {
    // Two thirds at a steady pile of 45-50 mm, the rest spread over 0-60 mm.
    const double h = k % 3 ? 45e-3 + 5e-3 * gsl_rng_uniform(r) : 60e-3 * gsl_rng_uniform(r);
    const PileState st = pile_state(p, h, exit, v);
    samples.push_back({h, st.n_per_m2 * (1 + 0.05 * gsl_ran_ugaussian(r)),
                       st.u_m_s * (1 + 0.1 * gsl_ran_ugaussian(r)),
                       st.sigma_m_s * (1 + 0.05 * gsl_ran_ugaussian(r))});
  }
  gsl_rng_free(r);
  const PileCalibration c = calibrate_pile(samples, exit, v);
  // 24 bins of 2.5 mm over 0-60 mm, all with at least 10 frames (about 83 each outside the
  // steady pile).
  EXPECT_EQ(c.bins, 24u);
  ASSERT_EQ(c.speed.names, (std::vector<std::string>{"a_p", "h_p_m"}));
  EXPECT_TRUE(c.speed.weighted);
  // The bin means average the law over 2.5 mm; its curvature biases them by < 0.2% here.
  EXPECT_GT(c.speed.chi2_per_dof, 0.4);
  EXPECT_LT(c.speed.chi2_per_dof, 2.0);
  EXPECT_NEAR(c.parameters.a_p, p.a_p, 3 * c.speed.errors[0]);
  EXPECT_NEAR(c.parameters.h_p_m, p.h_p_m, 3 * c.speed.errors[1]);
  // A bin needs min_bin_frames: at 100, only the two crowded bins (about 2000 frames each) and none
  // of the spread ones qualify, fewer than 5, and the frames are fitted directly.
  const PileCalibration crowded = calibrate_pile(samples, exit, v, PileParameters{}, {2.5e-3, 100});
  EXPECT_EQ(crowded.bins, 0u);
}

TEST(PileCalibration, PropagatedCriticalSizeErrorMatchesMonteCarlo) {
  // Noisy samples (5%): the linear propagation sigma(d_c) = sqrt(J C J^T) against the spread of
  // d_c over 300 parameter draws from the fits' own Gaussian (Cholesky of each covariance).
  // Agreement within 25% (the Monte Carlo estimate alone has ~4% sampling error; the rest is
  // the non-linearity of d_c in the parameters).
  const PileParameters p = known_pile();
  const double exit = 0.018, v = 2.42;
  const PileCalibration c = calibrate_pile(pile_samples(p, exit, v, 0.05, 7), exit, v);
  const double inflow = 0.7 * max_dilute_flux(c.parameters, exit, v).q_max_per_s;
  const CriticalSize dc = critical_exit_size_with_error(c, inflow, v, 2.5e-3, 0.059);
  ASSERT_GT(dc.sigma_m, 0.0);
  gsl_rng* r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, 11);
  const FitResult* fits[] = {&c.density, &c.speed, &c.spread};
  double sum = 0, sum2 = 0;
  const int draws = 300;
  for (int k = 0; k < draws; ++k) {
    PileParameters q = c.parameters;
    for (const FitResult* f : fits) {
      const std::size_t n = f->values.size();
      std::vector<double> cov(n * n);
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j)
          cov[i * n + j] = f->correlation[i][j] * f->errors[i] * f->errors[j];
      gsl_matrix_view L = gsl_matrix_view_array(cov.data(), n, n);
      ASSERT_EQ(gsl_linalg_cholesky_decomp1(&L.matrix), 0);
      std::vector<double> z(n), x = f->values;
      for (auto& zi : z) zi = gsl_ran_ugaussian(r);
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j <= i; ++j) x[i] += gsl_matrix_get(&L.matrix, i, j) * z[j];
      for (std::size_t i = 0; i < n; ++i) {
        const std::string& name = f->names[i];
        if (name == "n_sat_per_m2") q.n_sat_per_m2 = x[i];
        if (name == "h_n_m") q.h_n_m = x[i];
        if (name == "a") q.a = x[i];
        if (name == "h_u_m") q.h_u_m = x[i];
        if (name == "u_floor_m_s") q.c = x[i] * x[i] / (q.g_m_s2 * exit);
        if (name == "s") q.s = x[i];
        if (name == "h_s_m") q.h_s_m = x[i];
        if (name == "sigma_floor_m_s") q.sigma_floor_m_s = x[i];
      }
    }
    const double d = critical_exit_size(q, inflow, v, 2.5e-3, 0.059);
    sum += d;
    sum2 += d * d;
  }
  gsl_rng_free(r);
  const double mean = sum / draws, sd = std::sqrt(sum2 / draws - mean * mean);
  EXPECT_NEAR(dc.sigma_m / sd, 1.0, 0.25) << "linear " << dc.sigma_m << " m, MC " << sd << " m";
  EXPECT_NEAR(mean, dc.d_c_m, 3 * sd / std::sqrt(draws) + 0.2 * sd);
}

// A parameter whose Jacobian column vanishes (exp(-x / 1 mm) underflows to 0 at x >= 1 m, as a
// fitted decay length far below the samples' pile heights does): the data do not determine it,
// so its error is infinite, not GSL's zero, and no correlation is NaN. The other parameter keeps
// the straight line's exact error, 1 / sqrt(sum x^2) at unit sigma.
TEST(Fit, AParameterTheDataDoNotDetermineHasAnInfiniteError) {
  Model m;
  m.name = "line plus a vanished decay";
  m.parameter_names = {"a", "b"};
  m.value = [](double x, const std::vector<double>& p) {
    return p[0] * x + p[1] * std::exp(-x / 1e-3);
  };
  std::vector<double> x, y, sigma;
  double sum_x2 = 0;
  for (int k = 1; k <= 10; ++k) {
    x.push_back(k);
    y.push_back(3.0 * k + (k % 2 ? 0.5 : -0.5));
    sigma.push_back(1.0);
    sum_x2 += k * k;
  }
  const FitResult r = fit(m, x, y, sigma, {1.0, 1.0});
  EXPECT_NEAR(r.errors[0], 1 / std::sqrt(sum_x2), 1e-6 / std::sqrt(sum_x2));
  EXPECT_TRUE(std::isinf(r.errors[1]));
  for (const auto& row : r.correlation)
    for (double c : row) EXPECT_FALSE(std::isnan(c));
  EXPECT_EQ(r.correlation[0][1], 0.0);
  EXPECT_EQ(r.correlation[1][1], 1.0);
}

// An undetermined parameter (infinite error) in a calibration: a quantity that depends on it has
// an infinite propagated error (fit pile once printed "d_c +- -nan"), one that does not keeps the
// error it had.
TEST(PileCalibration, AnUndeterminedParameterMakesOnlyWhatDependsOnItUnknown) {
  const PileParameters p = known_pile();
  const double exit = 0.018, v = 2.42;
  PileCalibration c = calibrate_pile(pile_samples(p, exit, v, 0.05, 7), exit, v);
  const double inflow = 0.7 * max_dilute_flux(c.parameters, exit, v).q_max_per_s;
  auto density_scale = [](const PileParameters& q) { return q.n_sat_per_m2; };
  const double before = propagated_sigma(c, density_scale);
  ASSERT_GT(before, 0.0);
  ASSERT_TRUE(std::isfinite(critical_exit_size_with_error(c, inflow, v, 2.5e-3, 0.059).sigma_m));
  // The speed law's first parameter, as fit() reports a parameter it cannot determine.
  ASSERT_FALSE(c.speed.names.empty());
  c.speed.errors[0] = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < c.speed.correlation.size(); ++k)
    c.speed.correlation[0][k] = c.speed.correlation[k][0] = k == 0 ? 1.0 : 0.0;
  EXPECT_TRUE(std::isinf(critical_exit_size_with_error(c, inflow, v, 2.5e-3, 0.059).sigma_m));
  EXPECT_DOUBLE_EQ(propagated_sigma(c, density_scale), before);
}

TEST(PileCalibration, RefusesWhatItCannotDetermine) {
  const PileParameters p = known_pile();
  auto few = pile_samples(p, 0.018, 2.42, 0.0, 1);
  few.resize(4);
  EXPECT_THROW(calibrate_pile(few, 0.018, 2.42), FitRefused);
  auto flat = pile_samples(p, 0.018, 2.42, 0.0, 1);
  for (auto& s : flat) s.h_m = 0.01;
  EXPECT_THROW(calibrate_pile(flat, 0.018, 2.42), FitRefused);
  EXPECT_THROW(calibrate_pile(pile_samples(p, 0.018, 2.42, 0.0, 1), 0.0, 2.42), FitRefused);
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
    EXPECT_NE(std::string(e.what()).find("line 3, column 'Q'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_csv("D_m,Q\n0.01,nan\n"), TableError);
  EXPECT_THROW(parse_csv("D_m,Q\n0.01\n"), TableError);
}

namespace {
// Exact samples of the hump law at one exit over h = 1-60 mm, the spread floor scaled as
// sqrt(g D) with the speeds, so the model's Q_max grows exactly as D^{3/2} across exits.
PileCalibration hump_calibration(double exit, double v) {
  PileParameters p = drift_pile();
  p.s = 0;
  p.sigma_floor_m_s = 0.2 * std::sqrt(exit / 0.018);
  std::vector<PileSample> samples;
  for (int k = 1; k <= 60; ++k) {
    const double h = 1e-3 * k;
    const PileState st = pile_state(p, h, exit, v);
    samples.push_back({h, st.n_per_m2, st.u_m_s, st.sigma_m_s});
  }
  return calibrate_pile(samples, exit, v, PileParameters{}, PileFitOptions{0.0, 10});
}
}  // namespace

TEST(PileExits, PowerLawMaximaInterpolateExactly) {
  const double v = 3.14;
  const std::vector<PileCalibration> cals = {hump_calibration(0.024, v), hump_calibration(0.014, v),
                                             hump_calibration(0.018, v)};
  const double q14 = max_dilute_flux(cals[1].parameters, 0.014, v).q_max_per_s;
  const double inflow = 1.3 * q14;  // between the 14 and 18 mm maxima
  const CriticalFromExits c = critical_exit_size_from_exits(cals, inflow);
  ASSERT_EQ(c.exits.size(), 3u);
  EXPECT_EQ(c.exits[0].exit_m, 0.014);  // sorted by exit
  EXPECT_EQ(c.lower, 0u);
  EXPECT_FALSE(c.extrapolated);
  EXPECT_NEAR(c.alpha, 1.5, 1e-6);
  EXPECT_NEAR(c.d_c_m / (0.014 * std::pow(1.3, 2.0 / 3.0)), 1.0, 1e-6);
  // Exact samples: no error to propagate.
  EXPECT_LT(c.sigma_m, 1e-6 * c.d_c_m);
  // Above every maximum: the two largest exits, extrapolated.
  const CriticalFromExits high = critical_exit_size_from_exits(cals, 10 * q14);
  EXPECT_TRUE(high.extrapolated);
  EXPECT_EQ(high.lower, 1u);
  EXPECT_NEAR(high.d_c_m / (0.014 * std::pow(10.0, 2.0 / 3.0)), 1.0, 1e-6);
}

TEST(PileExits, ErrorFromTheMaximaMatchesMonteCarlo) {
  // Noisy samples at two exits: the reported sigma(d_c), propagated from each exit's Q_max
  // error, against the spread of the power-law crossing over 20000 Gaussian draws of the two
  // maxima (an independent calculation of the same interpolation). Within 5%.
  const double v = 3.14;
  std::vector<PileCalibration> cals;
  gsl_rng* r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, 3);
  for (double exit : {0.014, 0.018}) {
    PileCalibration exact = hump_calibration(exit, v);
    std::vector<PileSample> samples;
    for (int k = 0; k < 600; ++k) {
      const double h = 1e-3 + 59e-3 * gsl_rng_uniform(r);
      const PileState st = pile_state(exact.parameters, h, exit, v);
      samples.push_back({h, st.n_per_m2 * (1 + 0.05 * gsl_ran_ugaussian(r)),
                         st.u_m_s * (1 + 0.1 * gsl_ran_ugaussian(r)),
                         st.sigma_m_s * (1 + 0.05 * gsl_ran_ugaussian(r))});
    }
    cals.push_back(calibrate_pile(samples, exit, v));
  }
  const double inflow = 0.5 * (max_dilute_flux(cals[0].parameters, 0.014, v).q_max_per_s +
                               max_dilute_flux(cals[1].parameters, 0.018, v).q_max_per_s);
  const CriticalFromExits c = critical_exit_size_from_exits(cals, inflow);
  ASSERT_GT(c.exits[0].sigma_per_s, 0.0);
  double sum = 0, sum2 = 0;
  const int draws = 20000;
  for (int k = 0; k < draws; ++k) {
    const double qa = c.exits[0].q_max_per_s + c.exits[0].sigma_per_s * gsl_ran_ugaussian(r);
    const double qb = c.exits[1].q_max_per_s + c.exits[1].sigma_per_s * gsl_ran_ugaussian(r);
    const double alpha = std::log(qb / qa) / std::log(0.018 / 0.014);
    const double d = 0.014 * std::pow(inflow / qa, 1 / alpha);
    sum += d;
    sum2 += d * d;
  }
  gsl_rng_free(r);
  const double mean = sum / draws, sd = std::sqrt(sum2 / draws - mean * mean);
  EXPECT_NEAR(c.sigma_m / sd, 1.0, 0.05) << "linear " << c.sigma_m << " m, MC " << sd << " m";
}

TEST(PileExits, RefusesWhatItCannotCompare) {
  const double v = 3.14;
  const PileCalibration a = hump_calibration(0.014, v), b = hump_calibration(0.018, v);
  EXPECT_THROW(critical_exit_size_from_exits({a}, 1000), FitRefused);
  EXPECT_THROW(critical_exit_size_from_exits({a, a}, 1000), FitRefused);
  EXPECT_THROW(critical_exit_size_from_exits({a, hump_calibration(0.018, 4.68)}, 1000), FitRefused);
  // A calibration whose samples stop below the maximum (the piles never passed it).
  PileCalibration short_piles = b;
  short_piles.h_max_m = 10e-3;
  try {
    critical_exit_size_from_exits({a, short_piles}, 1000);
    FAIL();
  } catch (const FitRefused& e) {
    EXPECT_NE(std::string(e.what()).find("never passed the maximum"), std::string::npos)
        << e.what();
  }
}

namespace {

// y = C (x - x0)^1.5 with Gaussian noise of standard deviation `noise` (GSL's generator, fixed
// seed): a Beverloo-like form, nonlinear in x0.
void noisy_beverloo(std::size_t n, double noise, std::vector<double>& x, std::vector<double>& y) {
  gsl_rng* rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 11);
  x.clear();
  y.clear();
  for (std::size_t i = 0; i < n; ++i) {
    x.push_back(0.010 + 0.02 * static_cast<double>(i) / static_cast<double>(n - 1));
    y.push_back(2e5 * std::pow(x.back() - 0.003, 1.5) + gsl_ran_gaussian(rng, noise));
  }
  gsl_rng_free(rng);
}

Model beverloo_like() {
  Model m;
  m.name = "beverloo_like";
  m.parameter_names = {"C", "x0"};
  m.value = [](double x, const std::vector<double>& p) { return p[0] * std::pow(x - p[1], 1.5); };
  return m;
}

}  // namespace

// The linearised leave-one-out error (one fit, leverages) against its definition (n refits):
// equal for a straight line, within 3% for the Beverloo-like form on 12 noisy points.
TEST(LeaveOneOut, LinearisedMatchesRefitting) {
  Model line;
  line.name = "line";
  line.parameter_names = {"a", "b"};
  line.value = [](double x, const std::vector<double>& p) { return p[0] + p[1] * x; };
  std::vector<double> x, y;
  noisy_beverloo(12, 40.0, x, y);
  FitOptions refit, linearised;
  refit.leave_one_out = LeaveOneOut::refit;
  linearised.leave_one_out = LeaveOneOut::linearised;
  const double a = fit(line, x, y, {}, {0, 1e4}, refit).loo_rms;
  const double b = fit(line, x, y, {}, {0, 1e4}, linearised).loo_rms;
  EXPECT_NEAR(b, a, 1e-9 * a);
  const double c = fit(beverloo_like(), x, y, {}, {1.5e5, 0.002}, refit).loo_rms;
  const double d = fit(beverloo_like(), x, y, {}, {1.5e5, 0.002}, linearised).loo_rms;
  EXPECT_GT(c, 0);
  EXPECT_NEAR(d, c, 0.03 * c);
}

// 1e5 rows take one fit (the refits took minutes for 1e4): the error is the noise's standard
// deviation, inflated by sqrt(1 + p/n), within its sampling error (1/sqrt(2n) relative) x 4.
TEST(LeaveOneOut, LargeTableCostsOneFit) {
  std::vector<double> x, y;
  const double noise = 25.0;
  noisy_beverloo(100000, noise, x, y);
  const FitResult r = fit(beverloo_like(), x, y, {}, {1.5e5, 0.002});
  EXPECT_NEAR(r.loo_rms, noise, 4 * noise / std::sqrt(2e5));
}

// An empty table (a header only) is refused by every form, before any starting value reads it.
TEST(LeaveOneOut, EmptyTablesAreRefused) {
  const std::vector<double> none;
  EXPECT_THROW(fit_beverloo(setup2d(), none, none), FitRefused);
  EXPECT_THROW(fit_mankoc(setup2d(), none, none), FitRefused);
  EXPECT_THROW(fit_janda(setup2d(), none, none), FitRefused);
}

// A byte order mark is skipped; an exactly repeated row is kept with a warning naming both lines.
TEST(Table, ByteOrderMarkAndRepeatedRows) {
  const Table t = parse_csv(
      "\xEF\xBB\xBF"
      "D_m,Q\n0.01,100\n0.02,200\n0.01,100\n",
      "t.csv");
  ASSERT_TRUE(t.has("D_m"));
  EXPECT_EQ(t.rows(), 3u);
  ASSERT_EQ(t.warnings.size(), 1u);
  EXPECT_NE(t.warnings[0].find("line 4 repeats line 2"), std::string::npos) << t.warnings[0];
}

#include "theory/beverloo.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace granflow::theory {

double beverloo_exponent(int dimension) {
  return dimension == 3 ? 2.5 : 1.5;
}

Model beverloo_model(const DischargeSetup& s) {
  const double a = s.prefactor, d = s.grain_diameter_m, p_fixed = beverloo_exponent(s.dimension);
  const bool free = s.free_exponent;
  Model m;
  m.name = free ? "beverloo (free exponent)" : "beverloo";
  m.parameter_names =
      free ? std::vector<std::string>{"C", "k", "p"} : std::vector<std::string>{"C", "k"};
  m.value = [=](double x, const std::vector<double>& p) {
    const double gap = x - p[1] * d;
    if (gap <= 0) return 0.0;
    return p[0] * a * std::pow(gap, free ? p[2] : p_fixed);
  };
  m.gradient = [=](double x, const std::vector<double>& p, std::vector<double>& g) {
    const double e = free ? p[2] : p_fixed;
    const double gap = x - p[1] * d;
    if (gap <= 0) {
      std::fill(g.begin(), g.end(), 0.0);
      return;
    }
    const double q = a * std::pow(gap, e);
    g[0] = q;
    g[1] = -p[0] * a * e * d * std::pow(gap, e - 1);
    if (free) g[2] = p[0] * q * std::log(gap);
  };
  return m;
}

Model mankoc_model(const DischargeSetup& s) {
  const double a = s.prefactor, d = s.grain_diameter_m, e = beverloo_exponent(s.dimension);
  Model m;
  m.name = "mankoc";
  m.parameter_names = {"C", "b"};
  m.value = [=](double x, const std::vector<double>& p) {
    const double gap = x - d;
    if (gap <= 0) return 0.0;
    return p[0] * a * std::pow(gap, e) * (1 - 0.5 * std::exp(-p[1] * gap / d));
  };
  return m;
}

Model janda_model(const DischargeSetup& s) {
  const double a = s.prefactor, e = beverloo_exponent(s.dimension);
  Model m;
  m.name = "janda";
  m.parameter_names = {"C", "alpha1", "alpha2_m"};
  m.value = [=](double x, const std::vector<double>& p) {
    return p[0] * a * std::pow(x, e) * (1 - p[1] * std::exp(-x / (2 * p[2])));
  };
  return m;
}

namespace {

// `parameters`: the form's count; one point more is needed to test the fit, and the starting
// values read the table's largest exit, which an empty table does not have.
void check_table(const std::vector<double>& x, const std::vector<double>& y, std::size_t parameters,
                 const std::vector<std::size_t>& lines) {
  if (x.size() <= parameters)
    throw FitRefused("too few points: " + std::to_string(x.size()) + " for " +
                     std::to_string(parameters) + " parameters (need at least " +
                     std::to_string(parameters + 1) + ")");
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] > 0)) {
      std::ostringstream o;
      o << point_label(lines, i) << ": exit size " << x[i] << " m is not positive";
      throw FitRefused(o.str());
    }
    if (!(y[i] > 0)) {
      std::ostringstream o;
      o << point_label(lines, i) << ": rate " << y[i]
        << " is not positive (a blocked exit is not on "
        << "the dense branch)";
      throw FitRefused(o.str());
    }
  }
}

}  // namespace

FitResult fit_beverloo(const DischargeSetup& s, const std::vector<double>& x,
                       const std::vector<double>& y, const std::vector<double>& sigma) {
  check_table(x, y, s.free_exponent ? 3 : 2, s.source_lines);
  const double e = beverloo_exponent(s.dimension);
  // Start: straight line through (D, Q^{1/p}) by least squares.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double t = std::pow(y[i], 1.0 / e);
    sx += x[i];
    sy += t;
    sxx += x[i] * x[i];
    sxy += x[i] * t;
  }
  const double den = n * sxx - sx * sx;
  if (!(den > 1e-12 * n * sxx))
    throw FitRefused("all exit sizes are equal: the law cannot be fitted");
  const double slope = (n * sxy - sx * sy) / den, icpt = (sy - slope * sx) / n;
  if (!(slope > 0))
    throw FitRefused("the rate does not grow with the exit size: not a Beverloo branch");
  const double c0 = std::pow(slope, e) / s.prefactor, k0 = -icpt / (slope * s.grain_diameter_m);
  std::vector<double> start{c0, k0};
  if (s.free_exponent) start.push_back(e);
  const double dmin = *std::min_element(x.begin(), x.end());
  FitResult r = fit(beverloo_model(s), x, y, sigma, start);
  const double kd = r.values[1] * s.grain_diameter_m;
  if (dmin <= kd) {
    std::ostringstream o;
    o << "the smallest exit D = " << dmin << " m is not above k d = " << kd
      << " m: those points are not on the Beverloo branch; drop them or fit a form with "
         "small-orifice corrections (mankoc)";
    throw FitRefused(o.str());
  }
  return r;
}

FitResult fit_mankoc(const DischargeSetup& s, const std::vector<double>& x,
                     const std::vector<double>& y, const std::vector<double>& sigma) {
  check_table(x, y, 2, s.source_lines);
  for (double xi : x)
    if (xi <= s.grain_diameter_m)
      throw FitRefused("an exit no wider than a grain (D <= d) is outside the Mankoc form");
  // Start from the large-orifice limit: C from the largest exit, b = 0.05 (physics.md 3).
  const auto imax = static_cast<std::size_t>(std::max_element(x.begin(), x.end()) - x.begin());
  const double gap = x[imax] - s.grain_diameter_m;
  const double c0 = y[imax] / (s.prefactor * std::pow(gap, beverloo_exponent(s.dimension)));
  return fit(mankoc_model(s), x, y, sigma, {c0, 0.05});
}

FitResult fit_janda(const DischargeSetup& s, const std::vector<double>& x,
                    const std::vector<double>& y, const std::vector<double>& sigma) {
  check_table(x, y, 3, s.source_lines);
  // Start: C from the largest exit as if the deficit had vanished there, alpha1 = 0.5 and
  // alpha2 = 2 d (a few grain diameters, physics.md 3).
  const auto imax = static_cast<std::size_t>(std::max_element(x.begin(), x.end()) - x.begin());
  const double c0 = y[imax] / (s.prefactor * std::pow(x[imax], beverloo_exponent(s.dimension)));
  FitResult r = fit(janda_model(s), x, y, sigma, {c0, 0.5, 2 * s.grain_diameter_m});
  // Over a narrow range of D the deficit term trades off against C, and at alpha1 = 0 alpha2
  // drops out (a singular Jacobian: fit() gives it an infinite error; exact data give every
  // determined parameter a zero one): refuse rather than report parameters the data do not fix.
  const bool all_exact =
      !r.weighted && std::all_of(r.errors.begin(), r.errors.end(), [](double e) { return e == 0; });
  for (std::size_t k = 0; k < r.values.size() && !all_exact; ++k)
    if (!(std::abs(r.values[k]) > r.errors[k]) || r.errors[k] == 0) {
      std::ostringstream o;
      o << "the data do not determine the Janda parameters: " << r.names[k] << " = " << r.values[k]
        << " +- " << r.errors[k]
        << " (the exits span too narrow a range of D/d for the deficit term; fit Beverloo or "
           "Mankoc, or add exits)";
      throw FitRefused(o.str());
    }
  return r;
}

}  // namespace granflow::theory

#include "theory/hou_scaling.hpp"

#include "theory/expression.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace granflow::theory {

double hou_lambda(double exit_m, double grain_m, double width_m) {
  return (exit_m / grain_m) * (exit_m / (width_m - exit_m));
}

std::vector<std::string> hou_forms() {
  return {"power", "power_offset", "saturating"};
}

Model hou_model(const std::string& form) {
  Model m;
  m.name = "hou " + form;
  if (form == "power") {
    m.parameter_names = {"a", "b"};
    m.value = [](double l, const std::vector<double>& p) { return p[0] * std::pow(l, p[1]); };
  } else if (form == "power_offset") {
    m.parameter_names = {"a", "b", "c"};
    m.value = [](double l, const std::vector<double>& p) {
      return p[0] * std::pow(l, p[1]) + p[2];
    };
  } else if (form == "saturating") {
    m.parameter_names = {"a", "l0"};
    m.value = [](double l, const std::vector<double>& p) {
      return p[0] * (1 - std::exp(-l / p[1]));
    };
  } else {
    try {
      const Expression e(form, {"lambda"});
      m.name = "hou user form " + form;
      m.parameter_names = e.parameters();
      if (!e.uses(0))
        throw FitRefused("the form '" + form +
                         "' does not use lambda (built-in forms: power|power_offset|saturating)");
      if (m.parameter_names.empty())
        throw FitRefused("the form '" + form + "' has no parameters to fit");
      m.value = [e](double l, const std::vector<double>& p) {
        std::vector<double> v{l};
        v.insert(v.end(), p.begin(), p.end());
        return e(v);
      };
    } catch (const ExpressionError& err) {
      throw FitRefused(
          "Hou form: neither power|power_offset|saturating nor a valid expression "
          "in lambda: " +
          std::string(err.what()));
    }
  }
  return m;
}

CollapseResult fit_hou(const std::string& form, const std::vector<HouPoint>& pts,
                       const std::map<std::string, double>& start_values) {
  std::vector<double> lam, q;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto& p = pts[i];
    if (!(p.exit_m > 0 && p.grain_m > 0 && p.width_m > p.exit_m && p.critical_rate > 0)) {
      std::ostringstream o;
      o << (p.source_line ? "line " + std::to_string(p.source_line)
                          : "data row " + std::to_string(i + 1))
        << ": need 0 < D < W, d > 0 and Q_c > 0 (D = " << p.exit_m << ", d = " << p.grain_m
        << ", W = " << p.width_m << ", Q_c = " << p.critical_rate << ")";
      throw FitRefused(o.str());
    }
    lam.push_back(hou_lambda(p.exit_m, p.grain_m, p.width_m));
    q.push_back(p.critical_rate);
  }
  const Model m = hou_model(form);
  // Start from the power law through log-log least squares.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(lam.size());
  for (std::size_t i = 0; i < lam.size(); ++i) {
    const double x = std::log(lam[i]), y = std::log(q[i]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double den = n * sxx - sx * sx;
  if (!(den > 1e-12 * n * sxx)) throw FitRefused("all points have the same lambda: nothing to fit");
  const double b = (n * sxy - sx * sy) / den, a = std::exp((sy - b * sx) / n);
  std::vector<double> start;
  if (form == "power") start = {a, b};
  if (form == "power_offset") start = {a, b, 0.0};
  if (form == "saturating") {
    const double qmax = *std::max_element(q.begin(), q.end());
    std::vector<double> sorted = lam;
    std::sort(sorted.begin(), sorted.end());
    const double lmed = sorted[sorted.size() / 2];
    start = {1.5 * qmax, lmed};
  }
  if (start.empty()) start.assign(m.parameter_names.size(), 1.0);  // the user's form
  for (std::size_t k = 0; k < m.parameter_names.size(); ++k) {
    const auto it = start_values.find(m.parameter_names[k]);
    if (it != start_values.end()) start[k] = it->second;
  }
  for (const auto& [name, value] : start_values)
    if (std::find(m.parameter_names.begin(), m.parameter_names.end(), name) ==
        m.parameter_names.end())
      throw FitRefused("start value for '" + name + "', which is not a parameter of " + m.name);
  CollapseResult r;
  r.fit = fit(m, lam, q, {}, start);
  std::map<std::string, std::pair<double, int>> groups;
  double all = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double rel = r.fit.residuals[i] / q[i];
    std::ostringstream key;
    key << "W=" << pts[i].width_m << " d=" << pts[i].grain_m;
    auto& g = groups[key.str()];
    g.first += rel * rel;
    ++g.second;
    all += rel * rel;
  }
  for (const auto& [k, v] : groups)
    r.group_rms_relative.emplace_back(k, std::sqrt(v.first / v.second));
  r.rms_relative = std::sqrt(all / n);
  return r;
}

}  // namespace granflow::theory

#include "theory/pile_exits.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace granflow::theory {

namespace {

std::string describe(const PileCalibration& c) {
  std::ostringstream o;
  o << "the calibration at D = " << c.exit_m * 1e3 << " mm, arrival " << c.arrival_m_s << " m/s";
  return o.str();
}

}  // namespace

CriticalFromExits critical_exit_size_from_exits(const std::vector<PileCalibration>& calibrations,
                                                double inflow_per_s) {
  if (calibrations.size() < 2)
    throw FitRefused("d_c from exits needs calibrations at two exits or more, got " +
                     std::to_string(calibrations.size()));
  if (!(inflow_per_s > 0)) throw FitRefused("the inflow must be positive");
  std::vector<const PileCalibration*> sorted;
  for (const PileCalibration& c : calibrations) sorted.push_back(&c);
  std::sort(sorted.begin(), sorted.end(),
            [](const auto* a, const auto* b) { return a->exit_m < b->exit_m; });
  CriticalFromExits out;
  const double v = sorted.front()->arrival_m_s;
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    const PileCalibration& c = *sorted[k];
    if (k > 0 && !(c.exit_m > sorted[k - 1]->exit_m))
      throw FitRefused("two calibrations share the exit D = " + std::to_string(c.exit_m * 1e3) +
                       " mm");
    if (std::abs(c.arrival_m_s - v) > 0.01 * std::max(v, 1e-12))
      throw FitRefused(describe(c) + " is at another arrival speed than " +
                       describe(*sorted.front()));
    const auto [m, sampled] = calibrated_maximum(c);
    if (!sampled) {
      std::ostringstream o;
      o << describe(c) << " has its maximum at h = " << m.h_at_max_m * 1e3
        << " mm, outside the sampled pile heights " << c.h_min_m * 1e3 << " - " << c.h_max_m * 1e3
        << " mm: its piles never passed the maximum";
      throw FitRefused(o.str());
    }
    ExitMaximum e;
    e.exit_m = c.exit_m;
    e.q_max_per_s = m.q_max_per_s;
    e.h_at_max_m = m.h_at_max_m;
    e.sigma_per_s = propagated_sigma(c, [&](const PileParameters& p) {
      return max_dilute_flux(p, c.exit_m, c.arrival_m_s).q_max_per_s;
    });
    out.exits.push_back(e);
  }
  const auto& ex = out.exits;
  std::size_t k = 0;
  while (k + 2 < ex.size() &&
         (ex[k].q_max_per_s - inflow_per_s) * (ex[k + 1].q_max_per_s - inflow_per_s) > 0)
    ++k;
  out.extrapolated =
      (ex[k].q_max_per_s - inflow_per_s) * (ex[k + 1].q_max_per_s - inflow_per_s) > 0;
  if (out.extrapolated && inflow_per_s < ex.front().q_max_per_s) k = 0;
  out.lower = k;
  const ExitMaximum &a = ex[k], &b = ex[k + 1];
  if (!(b.q_max_per_s > a.q_max_per_s))
    throw FitRefused("the model's Q_max does not grow from D = " + std::to_string(a.exit_m * 1e3) +
                     " to " + std::to_string(b.exit_m * 1e3) + " mm: no power law between them");
  // ln d_c = ln D_a + ln(Q_in/Q_a) / alpha, alpha = ln(Q_b/Q_a) / ln(D_b/D_a).
  const double la = std::log(a.q_max_per_s), lb = std::log(b.q_max_per_s),
               lq = std::log(inflow_per_s), span = std::log(b.exit_m / a.exit_m);
  out.alpha = (lb - la) / span;
  const double t = (lq - la) / (lb - la);  // fraction of the way from exit a to exit b in ln D
  out.d_c_m = a.exit_m * std::exp(t * span);
  // d ln d_c / d ln Q_a = span (t - 1) / (lb - la), d ln d_c / d ln Q_b = -span t / (lb - la).
  const double ga = span * (t - 1) / (lb - la) * a.sigma_per_s / a.q_max_per_s,
               gb = -span * t / (lb - la) * b.sigma_per_s / b.q_max_per_s;
  out.sigma_m = out.d_c_m * std::hypot(ga, gb);
  return out;
}

}  // namespace granflow::theory

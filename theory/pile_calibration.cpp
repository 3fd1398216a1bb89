#include "theory/pile_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

namespace granflow::theory {

namespace {

// One exit law: its model in h, how its fitted values enter PileParameters, and the sample
// column it fits.
struct Law {
  Model model;
  std::function<void(PileParameters&, const std::vector<double>&)> apply;
  double PileSample::*column;
  std::vector<double> start;
};

// decay_speed / decay_spread false: the floor-only forms (no memory of the arrival speed).
std::vector<Law> exit_laws(double exit_m, double v, const PileParameters& st,
                           const std::vector<PileSample>& samples, bool decay_speed,
                           bool decay_spread) {
  // Start values from the samples where they help (none given: the parameters' own).
  double n_max = st.n_sat_per_m2 / 1.1, u_min = std::sqrt(std::max(st.c, 0.0) * st.g_m_s2 * exit_m),
         s_min = st.sigma_floor_m_s;
  if (!samples.empty()) {
    n_max = 0;
    u_min = s_min = INFINITY;
  }
  for (const PileSample& s : samples) {
    n_max = std::max(n_max, s.n_per_m2);
    u_min = std::min(u_min, s.u_m_s);
    s_min = std::min(s_min, s.sigma_m_s);
  }
  const double g = st.g_m_s2;
  std::vector<Law> laws;
  laws.push_back(
      {{"n(h) = n_sat (1 - exp(-h/h_n))",
        {"n_sat_per_m2", "h_n_m"},
        [](double h, const std::vector<double>& p) { return p[0] * (1 - std::exp(-h / p[1])); },
        {}},
       [](PileParameters& q, const std::vector<double>& p) {
         q.n_sat_per_m2 = p[0];
         q.h_n_m = p[1];
       },
       &PileSample::n_per_m2,
       {1.1 * n_max, st.h_n_m}});
  // The exit-speed floor is fitted as u_floor = sqrt(c g D) (it cannot go negative there).
  auto set_floor = [g, exit_m](PileParameters& q, double u_floor) {
    q.c = u_floor * std::abs(u_floor) / (g * exit_m);
  };
  if (decay_speed) {
    laws.push_back({{"u(h) = a v exp(-h/h_u) + sqrt(c g D)",
                     {"a", "h_u_m", "u_floor_m_s"},
                     [v](double h, const std::vector<double>& p) {
                       return p[0] * v * std::exp(-h / p[1]) + p[2];
                     },
                     {}},
                    [set_floor](PileParameters& q, const std::vector<double>& p) {
                      q.a = p[0];
                      q.h_u_m = p[1];
                      set_floor(q, p[2]);
                    },
                    &PileSample::u_m_s,
                    {st.a, st.h_u_m, std::max(u_min, 1e-3)}});
  } else {
    laws.push_back({{"u(h) = sqrt(c g D)",
                     {"u_floor_m_s"},
                     [](double, const std::vector<double>& p) { return p[0]; },
                     {}},
                    [set_floor](PileParameters& q, const std::vector<double>& p) {
                      q.a = 0;
                      set_floor(q, p[0]);
                    },
                    &PileSample::u_m_s,
                    {std::max(u_min, 1e-3)}});
  }
  if (decay_spread) {
    laws.push_back({{"sigma(h) = s v exp(-h/h_s) + sigma_floor",
                     {"s", "h_s_m", "sigma_floor_m_s"},
                     [v](double h, const std::vector<double>& p) {
                       return p[0] * v * std::exp(-h / p[1]) + p[2];
                     },
                     {}},
                    [](PileParameters& q, const std::vector<double>& p) {
                      q.s = p[0];
                      q.h_s_m = p[1];
                      q.sigma_floor_m_s = p[2];
                    },
                    &PileSample::sigma_m_s,
                    {st.s, st.h_s_m, std::max(s_min, 1e-4)}});
  } else {
    laws.push_back({{"sigma(h) = sigma_floor",
                     {"sigma_floor_m_s"},
                     [](double, const std::vector<double>& p) { return p[0]; },
                     {}},
                    [](PileParameters& q, const std::vector<double>& p) {
                      q.s = 0;
                      q.sigma_floor_m_s = p[0];
                    },
                    &PileSample::sigma_m_s,
                    {std::max(s_min, 1e-4)}});
  }
  return laws;
}

}  // namespace

PileCalibration calibrate_pile(const std::vector<PileSample>& samples, double exit_m,
                               double arrival_m_s, const PileParameters& start) {
  if (!(exit_m > 0)) throw FitRefused("exit size must be positive");
  if (!(arrival_m_s >= 0)) throw FitRefused("arrival speed must be >= 0");
  if (samples.size() < 5)
    throw FitRefused("pile calibration needs at least 5 samples, got " +
                     std::to_string(samples.size()));
  double h_lo = INFINITY, h_hi = -INFINITY;
  for (const PileSample& s : samples) {
    if (!std::isfinite(s.h_m) || !std::isfinite(s.n_per_m2) || !std::isfinite(s.u_m_s) ||
        !std::isfinite(s.sigma_m_s))
      throw FitRefused("a sample is not finite");
    h_lo = std::min(h_lo, s.h_m);
    h_hi = std::max(h_hi, s.h_m);
  }
  if (!(h_hi > h_lo))
    throw FitRefused("all samples have the same pile height: the laws in h are undetermined");
  PileCalibration out;
  out.parameters = start;
  out.exit_m = exit_m;
  out.arrival_m_s = arrival_m_s;
  std::vector<double> h;
  for (const PileSample& s : samples) h.push_back(s.h_m);
  FitOptions opt;
  opt.leave_one_out = false;
  FitResult* slots[] = {&out.density, &out.speed, &out.spread};
  const std::vector<Law> full = exit_laws(exit_m, arrival_m_s, start, samples, true, true);
  const std::vector<Law> floor = exit_laws(exit_m, arrival_m_s, start, samples, false, false);
  bool* decays[] = {nullptr, &out.speed_decays, &out.spread_decays};
  for (std::size_t k = 0; k < full.size(); ++k) {
    std::vector<double> y;
    for (const PileSample& s : samples) y.push_back(s.*full[k].column);
    if (k == 0) {
      *slots[k] = fit(full[k].model, h, y, {}, full[k].start, opt);
      full[k].apply(out.parameters, slots[k]->values);
      continue;
    }
    // The decaying form only where the samples determine it: every parameter larger than its
    // standard error and a lower AIC than the floor alone. Otherwise the pile heights sampled
    // show no memory of the arrival speed, and the floor is what they measure.
    const FitResult flat = fit(floor[k].model, h, y, {}, floor[k].start, opt);
    bool use_full = arrival_m_s > 0;
    FitResult decaying;
    if (use_full) {
      try {
        decaying = fit(full[k].model, h, y, {}, full[k].start, opt);
        for (std::size_t i = 0; i < decaying.values.size(); ++i)
          use_full = use_full && std::abs(decaying.values[i]) > decaying.errors[i];
        use_full = use_full && decaying.aic < flat.aic;
      } catch (const FitRefused&) {
        use_full = false;
      }
    }
    *decays[k] = use_full;
    *slots[k] = use_full ? decaying : flat;
    (use_full ? full : floor)[k].apply(out.parameters, slots[k]->values);
  }
  return out;
}

CriticalSize critical_exit_size_with_error(const PileCalibration& cal, double inflow_per_s,
                                           double arrival_m_s, double d_lo_m, double d_hi_m) {
  CriticalSize out;
  out.d_c_m = critical_exit_size(cal.parameters, inflow_per_s, arrival_m_s, d_lo_m, d_hi_m);
  // The laws as calibrated (at the calibration's exit and speed), to re-apply perturbed values.
  const std::vector<Law> laws = exit_laws(cal.exit_m, cal.arrival_m_s, cal.parameters, {},
                                          cal.speed_decays, cal.spread_decays);
  const FitResult* fits[] = {&cal.density, &cal.speed, &cal.spread};
  double var = 0;
  for (std::size_t k = 0; k < laws.size(); ++k) {
    const FitResult& f = *fits[k];
    const std::size_t np = f.values.size();
    std::vector<double> grad(np, 0.0);
    for (std::size_t i = 0; i < np; ++i) {
      const double step = 1e-3 * std::max(std::abs(f.values[i]), f.errors[i]);
      if (!(step > 0)) continue;
      auto d_c_with = [&](double delta) {
        PileParameters p = cal.parameters;
        std::vector<double> v = f.values;
        v[i] += delta;
        laws[k].apply(p, v);
        return critical_exit_size(p, inflow_per_s, arrival_m_s, d_lo_m, d_hi_m);
      };
      grad[i] = (d_c_with(step) - d_c_with(-step)) / (2 * step);
    }
    for (std::size_t i = 0; i < np; ++i)
      for (std::size_t j = 0; j < np; ++j)
        var += grad[i] * grad[j] * f.correlation[i][j] * f.errors[i] * f.errors[j];
  }
  out.sigma_m = std::sqrt(std::max(var, 0.0));
  return out;
}

}  // namespace granflow::theory

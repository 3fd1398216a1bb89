#include "theory/pile_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>

namespace granflow::theory {

namespace {

// One candidate form of an exit law: its model in h, how its fitted values enter
// PileParameters (a form without a term sets that term to "absent"), the sample column it fits
// and its start values.
struct Form {
  Model model;
  std::function<void(PileParameters&, const std::vector<double>&)> apply;
  double PileSample::*column;
  std::vector<double> start;
  // Further start points: the fit from each is kept if it reaches a lower chi^2 (forms whose
  // least-squares surface has more than one valley).
  std::vector<std::vector<double>> more_starts = {};
};

using Params = const std::vector<double>&;

// Physical ranges: every pile height scale positive, the amplitudes a, s, a_p and the speed floor
// non-negative (a negative floor under the drift would send the exit state upwards) and the
// floor deficit b in [0, 1]. Outside them a form can alias another (the build-up form with
// h_r < 0 and b < 0 is the arrival-speed memory form), so such fits are not candidates.
bool physical(const FitResult& r) {
  for (std::size_t i = 0; i < r.values.size(); ++i) {
    const std::string& n = r.names[i];
    const double v = r.values[i];
    if (n.rfind("h_", 0) == 0 && !(v > 0)) return false;
    if ((n == "a" || n == "s" || n == "a_p" || n == "u_floor_m_s") && !(v >= 0)) return false;
    if (n == "b" && !(v >= 0 && v <= 1)) return false;
  }
  return true;
}

// The candidate forms of the three laws: [0] n(h), [1] u(h), [2] sigma(h). At v = 0 the
// arrival-speed terms vanish and only the forms without them are offered.
std::vector<std::vector<Form>> exit_law_forms(double exit_m, double v, const PileParameters& st,
                                              const std::vector<PileSample>& samples) {
  // Start values from the samples where there are any, else from the parameters themselves.
  double n_max = st.n_sat_per_m2 / 1.1, u_min = std::sqrt(std::max(st.c, 0.0) * st.g_m_s2 * exit_m),
         s_min = st.sigma_floor_m_s, u_max = st.a_p * std::sqrt(st.g_m_s2 * exit_m);
  if (!samples.empty()) {
    n_max = u_max = 0;
    u_min = s_min = INFINITY;
  }
  for (const PileSample& s : samples) {
    n_max = std::max(n_max, s.n_per_m2);
    u_min = std::min(u_min, s.u_m_s);
    u_max = std::max(u_max, s.u_m_s);
    s_min = std::min(s_min, s.sigma_m_s);
  }
  u_min = std::max(u_min, 1e-3);
  s_min = std::max(s_min, 1e-4);
  const double g = st.g_m_s2;
  const double h_d0 = std::isfinite(st.h_d_m) ? st.h_d_m : 0.05;
  // The exit-speed floor is fitted as u_floor = sqrt(c g D) (it cannot go negative there).
  auto set_floor = [g, exit_m](PileParameters& q, double u_floor) {
    q.c = u_floor * std::abs(u_floor) / (g * exit_m);
  };
  std::vector<std::vector<Form>> laws(3);
  laws[0].push_back({{"n(h) = n_sat (1 - exp(-h/h_n))",
                      {"n_sat_per_m2", "h_n_m"},
                      [](double h, Params p) { return p[0] * (1 - std::exp(-h / p[1])); },
                      {}},
                     [](PileParameters& q, Params p) {
                       q.n_sat_per_m2 = p[0];
                       q.h_n_m = p[1];
                     },
                     &PileSample::n_per_m2,
                     {1.1 * n_max, st.h_n_m}});
  auto& u = laws[1];
  u.push_back({{"u(h) = sqrt(c g D)", {"u_floor_m_s"}, [](double, Params p) { return p[0]; }, {}},
               [set_floor](PileParameters& q, Params p) {
                 q.a = 0;
                 q.b = 0;
                 q.h_d_m = INFINITY;
                 set_floor(q, p[0]);
               },
               &PileSample::u_m_s,
               {u_min}});
  u.push_back({{"u(h) = sqrt(c g D) (1 - b exp(-h/h_r)) exp(-h/h_d)",
                {"u_floor_m_s", "b", "h_r_m", "h_d_m"},
                [](double h, Params p) {
                  return p[0] * (1 - p[1] * std::exp(-h / p[2])) * std::exp(-h / p[3]);
                },
                {}},
               [set_floor](PileParameters& q, Params p) {
                 q.a = 0;
                 set_floor(q, p[0]);
                 q.b = p[1];
                 q.h_r_m = p[2];
                 q.h_d_m = p[3];
               },
               &PileSample::u_m_s,
               {u_min, 0.5, st.h_r_m, h_d0},
               {{u_min, 0.5, 10e-3, h_d0},
                {u_min, 0.8, 10e-3, h_d0},
                {u_min, 0.8, 20e-3, 0.5 * h_d0},
                {u_min, 0.5, 20e-3, 0.5 * h_d0}}});
  u.push_back({{"u(h) = sqrt(c g D) exp(-h/h_d)",
                {"u_floor_m_s", "h_d_m"},
                [](double h, Params p) { return p[0] * std::exp(-h / p[1]); },
                {}},
               [set_floor](PileParameters& q, Params p) {
                 q.a = 0;
                 q.b = 0;
                 set_floor(q, p[0]);
                 q.h_d_m = p[1];
               },
               &PileSample::u_m_s,
               {u_min, h_d0}});
  if (v > 0) {
    u.push_back({{"u(h) = a v exp(-h/h_u) + sqrt(c g D)",
                  {"a", "h_u_m", "u_floor_m_s"},
                  [v](double h, Params p) { return p[0] * v * std::exp(-h / p[1]) + p[2]; },
                  {}},
                 [set_floor](PileParameters& q, Params p) {
                   q.a = p[0];
                   q.h_u_m = p[1];
                   q.b = 0;
                   q.h_d_m = INFINITY;
                   set_floor(q, p[2]);
                 },
                 &PileSample::u_m_s,
                 {st.a, st.h_u_m, u_min}});
    u.push_back({{"u(h) = a v exp(-h/h_u) + sqrt(c g D) exp(-h/h_d)",
                  {"a", "h_u_m", "u_floor_m_s", "h_d_m"},
                  [v](double h, Params p) {
                    return p[0] * v * std::exp(-h / p[1]) + p[2] * std::exp(-h / p[3]);
                  },
                  {}},
                 [set_floor](PileParameters& q, Params p) {
                   q.a = p[0];
                   q.h_u_m = p[1];
                   q.b = 0;
                   set_floor(q, p[2]);
                   q.h_d_m = p[3];
                 },
                 &PileSample::u_m_s,
                 {st.a, st.h_u_m, u_min, h_d0}});
  }
  // The forms above have no pile-driven drift; the ones below are that drift alone, over a
  // constant floor, and over the slowed floor.
  for (Form& f : u)
    f.apply = [inner = f.apply](PileParameters& q, Params p) {
      q.a_p = 0;
      inner(q, p);
    };
  const double scale = std::sqrt(g * exit_m);
  const double a_p0 = std::max(u_max, 1e-3) / scale;
  auto hump = [scale](double h, double a_p, double h_p) {
    return a_p * scale * (h / h_p) * std::exp(1 - h / h_p);
  };
  const std::vector<std::vector<double>> hump_starts = {{a_p0, 10e-3}, {a_p0, 40e-3}};
  auto with = [](std::vector<std::vector<double>> starts, std::vector<double> tail) {
    for (auto& s : starts) s.insert(s.end(), tail.begin(), tail.end());
    return starts;
  };
  u.push_back({{"u(h) = a_p sqrt(g D) (h/h_p) exp(1 - h/h_p)",
                {"a_p", "h_p_m"},
                [hump](double h, Params p) { return hump(h, p[0], p[1]); },
                {}},
               [](PileParameters& q, Params p) {
                 q.a = 0;
                 q.b = 0;
                 q.c = 0;
                 q.h_d_m = INFINITY;
                 q.a_p = p[0];
                 q.h_p_m = p[1];
               },
               &PileSample::u_m_s,
               {a_p0, st.h_p_m},
               hump_starts});
  u.push_back({{"u(h) = a_p sqrt(g D) (h/h_p) exp(1 - h/h_p) + sqrt(c g D)",
                {"a_p", "h_p_m", "u_floor_m_s"},
                [hump](double h, Params p) { return hump(h, p[0], p[1]) + p[2]; },
                {}},
               [set_floor](PileParameters& q, Params p) {
                 q.a = 0;
                 q.b = 0;
                 q.h_d_m = INFINITY;
                 q.a_p = p[0];
                 q.h_p_m = p[1];
                 set_floor(q, p[2]);
               },
               &PileSample::u_m_s,
               {0.5 * a_p0, st.h_p_m, 0.5 * u_min},
               with(hump_starts, {0.5 * u_min})});
  u.push_back(
      {{"u(h) = a_p sqrt(g D) (h/h_p) exp(1 - h/h_p) + sqrt(c g D) exp(-h/h_d)",
        {"a_p", "h_p_m", "u_floor_m_s", "h_d_m"},
        [hump](double h, Params p) { return hump(h, p[0], p[1]) + p[2] * std::exp(-h / p[3]); },
        {}},
       [set_floor](PileParameters& q, Params p) {
         q.a = 0;
         q.b = 0;
         q.a_p = p[0];
         q.h_p_m = p[1];
         set_floor(q, p[2]);
         q.h_d_m = p[3];
       },
       &PileSample::u_m_s,
       {0.5 * a_p0, st.h_p_m, 0.5 * u_min, h_d0},
       with(hump_starts, {0.5 * u_min, h_d0})});
  auto& sig = laws[2];
  sig.push_back(
      {{"sigma(h) = sigma_floor", {"sigma_floor_m_s"}, [](double, Params p) { return p[0]; }, {}},
       [](PileParameters& q, Params p) {
         q.s = 0;
         q.sigma_floor_m_s = p[0];
       },
       &PileSample::sigma_m_s,
       {s_min}});
  if (v > 0)
    sig.push_back({{"sigma(h) = s v exp(-h/h_s) + sigma_floor",
                    {"s", "h_s_m", "sigma_floor_m_s"},
                    [v](double h, Params p) { return p[0] * v * std::exp(-h / p[1]) + p[2]; },
                    {}},
                   [](PileParameters& q, Params p) {
                     q.s = p[0];
                     q.h_s_m = p[1];
                     q.sigma_floor_m_s = p[2];
                   },
                   &PileSample::sigma_m_s,
                   {st.s, st.h_s_m, s_min}});
  return laws;
}

// Bin means of the samples over h (each column with its standard error), the bins with at
// least min_frames samples.
struct Binned {
  std::vector<PileSample> mean, error;
};
Binned bin_samples(const std::vector<PileSample>& samples, double width, std::size_t min_frames) {
  Binned out;
  if (!(width > 0)) return out;
  std::vector<std::vector<const PileSample*>> bins;
  for (const PileSample& s : samples) {
    const auto b = static_cast<std::size_t>(std::max(s.h_m, 0.0) / width);
    if (b >= bins.size()) bins.resize(b + 1);
    bins[b].push_back(&s);
  }
  constexpr double PileSample::*columns[] = {&PileSample::h_m, &PileSample::n_per_m2,
                                             &PileSample::u_m_s, &PileSample::sigma_m_s};
  for (const auto& bin : bins) {
    if (bin.size() < std::max<std::size_t>(min_frames, 2)) continue;
    PileSample m{}, e{};
    const double count = static_cast<double>(bin.size());
    for (auto col : columns) {
      double sum = 0, sum2 = 0;
      for (const PileSample* s : bin) sum += s->*col;
      const double mean = sum / count;
      for (const PileSample* s : bin) sum2 += (s->*col - mean) * (s->*col - mean);
      m.*col = mean;
      e.*col = std::sqrt(sum2 / (count - 1) / count);
    }
    out.mean.push_back(m);
    out.error.push_back(e);
  }
  return out;
}

}  // namespace

PileCalibration calibrate_pile(const std::vector<PileSample>& samples, double exit_m,
                               double arrival_m_s, const PileParameters& start,
                               const PileFitOptions& options) {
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
  out.h_min_m = h_lo;
  out.h_max_m = h_hi;
  const Binned binned = bin_samples(samples, options.bin_width_m, options.min_bin_frames);
  const bool use_bins = binned.mean.size() >= 5;
  const std::vector<PileSample>& points = use_bins ? binned.mean : samples;
  out.bins = use_bins ? binned.mean.size() : 0;
  std::vector<double> h;
  for (const PileSample& s : points) h.push_back(s.h_m);
  FitOptions opt;
  opt.leave_one_out = LeaveOneOut::off;
  FitResult* slots[] = {&out.density, &out.speed, &out.spread};
  const auto laws = exit_law_forms(exit_m, arrival_m_s, start, points);
  for (std::size_t k = 0; k < laws.size(); ++k) {
    std::vector<double> y, sigma;
    for (const PileSample& s : points) y.push_back(s.*laws[k][0].column);
    if (use_bins) {
      for (const PileSample& e : binned.error) sigma.push_back(e.*laws[k][0].column);
      // A bin whose frames all agree (synthetic data) has no error to weigh it by.
      if (*std::min_element(sigma.begin(), sigma.end()) <= 0) sigma.clear();
    }
    // The form with the lowest AIC among those the samples determine (every parameter larger
    // than its standard error) within physical ranges; the first form is always a candidate.
    int best = -1;
    FitResult chosen;
    for (std::size_t c = 0; c < laws[k].size(); ++c) {
      FitResult r;
      bool fitted = false;
      std::vector<std::vector<double>> starts{laws[k][c].start};
      starts.insert(starts.end(), laws[k][c].more_starts.begin(), laws[k][c].more_starts.end());
      for (const auto& s0 : starts) {
        try {
          FitResult t = fit(laws[k][c].model, h, y, sigma, s0, opt);
          if (t.weighted && t.chi2_per_dof > 1)
            for (double& e : t.errors) e *= std::sqrt(t.chi2_per_dof);
          if (!fitted || t.chi2 < r.chi2) r = t;
          fitted = true;
        } catch (const FitRefused&) {
          if (c == 0) throw;
        }
      }
      if (!fitted) continue;
      bool determined = true;
      for (std::size_t i = 0; i < r.values.size(); ++i)
        determined = determined && std::abs(r.values[i]) > r.errors[i];
      if (c > 0 && (!determined || !physical(r))) continue;
      if (best < 0 || r.aic < chosen.aic) {
        best = static_cast<int>(c);
        chosen = r;
      }
    }
    out.form[k] = best;
    *slots[k] = chosen;
    laws[k][static_cast<std::size_t>(best)].apply(out.parameters, chosen.values);
  }
  return out;
}

CalibratedMaximum calibrated_maximum(const PileCalibration& cal) {
  const FluxMaximum m = max_dilute_flux(cal.parameters, cal.exit_m, cal.arrival_m_s);
  return {m, m.h_at_max_m >= cal.h_min_m && m.h_at_max_m <= cal.h_max_m};
}

double propagated_sigma(const PileCalibration& cal,
                        const std::function<double(const PileParameters&)>& quantity) {
  // The forms as calibrated (at the calibration's exit and speed), to re-apply perturbed values.
  const auto laws = exit_law_forms(cal.exit_m, cal.arrival_m_s, cal.parameters, {});
  const FitResult* fits[] = {&cal.density, &cal.speed, &cal.spread};
  double var = 0;
  for (std::size_t k = 0; k < laws.size(); ++k) {
    const Form& form = laws[k][static_cast<std::size_t>(cal.form[k])];
    const FitResult& f = *fits[k];
    const std::size_t np = f.values.size();
    std::vector<double> grad(np, 0.0);
    for (std::size_t i = 0; i < np; ++i) {
      const double spread = std::isfinite(f.errors[i]) ? f.errors[i] : 0.0;
      double step = 1e-3 * std::max(std::abs(f.values[i]), spread);
      if (!(step > 0) && !std::isfinite(f.errors[i])) step = 1e-9;
      if (!(step > 0)) continue;
      auto with = [&](double delta) {
        PileParameters p = cal.parameters;
        std::vector<double> v = f.values;
        v[i] += delta;
        form.apply(p, v);
        return quantity(p);
      };
      grad[i] = (with(step) - with(-step)) / (2 * step);
    }
    for (std::size_t i = 0; i < np; ++i) {
      if (std::isfinite(f.errors[i])) continue;
      // A parameter the samples do not determine (theory/fit.hpp): the quantity is unknown if
      // it depends on it, and untouched by it otherwise (its correlations are zero).
      if (grad[i] != 0) return std::numeric_limits<double>::infinity();
    }
    for (std::size_t i = 0; i < np; ++i)
      for (std::size_t j = 0; j < np; ++j)
        if (grad[i] != 0 && grad[j] != 0)
          var += grad[i] * grad[j] * f.correlation[i][j] * f.errors[i] * f.errors[j];
  }
  return std::sqrt(std::max(var, 0.0));
}

CriticalSize critical_exit_size_with_error(const PileCalibration& cal, double inflow_per_s,
                                           double arrival_m_s, double d_lo_m, double d_hi_m) {
  CriticalSize out;
  out.d_c_m = critical_exit_size(cal.parameters, inflow_per_s, arrival_m_s, d_lo_m, d_hi_m);
  out.sigma_m = propagated_sigma(cal, [&](const PileParameters& p) {
    return critical_exit_size(p, inflow_per_s, arrival_m_s, d_lo_m, d_hi_m);
  });
  return out;
}

}  // namespace granflow::theory

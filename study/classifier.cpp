#include "study/classifier.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace granflow::study {

std::string to_string(FlowState s) {
  switch (s) {
    case FlowState::dilute:
      return "dilute";
    case FlowState::dense:
      return "dense";
    case FlowState::stopped:
      return "stopped";
    case FlowState::undecided:
      break;
  }
  return "undecided";
}

namespace {

std::string fmt(const char* f, double a) {
  char b[64];
  std::snprintf(b, sizeof b, f, a);
  return b;
}

std::string rate_text(const RateEstimate& r) {
  return fmt("%.4g", r.value) + " +- " + fmt("%.2g", r.error) + " /s";
}

// Linear interpolation of a sampled series at t (clamped to its ends).
double value_at(const std::vector<double>& t, const std::vector<double>& v, double at) {
  if (t.empty()) return 0;
  if (at <= t.front()) return v.front();
  if (at >= t.back()) return v.back();
  const auto hi = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), at) - t.begin());
  const std::size_t lo = hi - 1;
  const double w = (at - t[lo]) / (t[hi] - t[lo]);
  return v[lo] + w * (v[hi] - v[lo]);
}

RateEstimate mean_and_error(const std::vector<double>& x) {
  RateEstimate r;
  const double n = static_cast<double>(x.size());
  for (double v : x) r.value += v / n;
  double ss = 0;
  for (double v : x) ss += (v - r.value) * (v - r.value);
  r.error = std::sqrt(ss / (n - 1) / n);
  return r;
}

// Least-squares slope of y against t with its standard error (n - 2 degrees of freedom).
RateEstimate slope_and_error(const std::vector<double>& t, const std::vector<double>& y) {
  const double n = static_cast<double>(t.size());
  double tm = 0, ym = 0;
  for (std::size_t i = 0; i < t.size(); ++i) tm += t[i] / n, ym += y[i] / n;
  double stt = 0, sty = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    stt += (t[i] - tm) * (t[i] - tm);
    sty += (t[i] - tm) * (y[i] - ym);
  }
  RateEstimate r;
  r.value = sty / stt;
  double ss = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double res = y[i] - ym - r.value * (t[i] - tm);
    ss += res * res;
  }
  r.error = std::sqrt(ss / (n - 2) / stt);
  return r;
}

}  // namespace

void check_rule(const ClassifierRule& r) {
  auto bad = [](const std::string& what) { throw std::invalid_argument(what); };
  if (!(r.window_start_fraction >= 0 && r.window_start_fraction < 1))
    bad("window start fraction " + fmt("%g", r.window_start_fraction) + ": allowed [0, 1)");
  if (r.blocks < 4 || r.blocks > 1000)
    bad("blocks " + std::to_string(r.blocks) + ": allowed 4 to 1000");
  if (!(r.z > 0 && r.z <= 10)) bad("z " + fmt("%g", r.z) + ": allowed (0, 10]");
  if (!(r.growth_tolerance_fraction > 0 && r.growth_tolerance_fraction < 1))
    bad("growth tolerance " + fmt("%g", r.growth_tolerance_fraction) + ": allowed (0, 1)");
  if (!(r.drift_fraction >= 0 && r.drift_fraction < r.growth_tolerance_fraction))
    bad("drift " + fmt("%g", r.drift_fraction) + ": allowed [0, growth tolerance " +
        fmt("%g", r.growth_tolerance_fraction) + ")");
  if (!(r.dense_pile_height_m > 0 && std::isfinite(r.dense_pile_height_m)))
    bad("dense pile height " + fmt("%g", r.dense_pile_height_m) + " m: allowed > 0");
  if (r.min_samples_per_block < 1) bad("min samples per block: allowed >= 1");
}

std::string describe_rule(const ClassifierRule& r) {
  const std::string z = fmt("%g", r.z), tol = fmt("%g", r.growth_tolerance_fraction);
  return "window: the last " + fmt("%g", 100 * (1 - r.window_start_fraction)) + "% of the run in " +
         std::to_string(r.blocks) +
         " blocks; G = least-squares slope of the particle count through the block means, "
         "with its standard error s_G; outflow and achieved inflow = mean block rates with "
         "their standard errors; T = " +
         tol + " x the scene's inflow rate. dense: G - " + z +
         " s_G > T, or the inflow queue grows faster than T while the outflow is below the "
         "target inflow by more than T + " +
         z + " s_out and the pile above the exit (when measured) is at least " +
         fmt("%g", r.dense_pile_height_m) +
         " m (a lower pile: the insertion band limits the flow, undecided). dilute: |G| + " + z +
         " s_G < T, G < " + z + " s_G or G < D = " + fmt("%g", r.drift_fraction) +
         " x the inflow rate (no growth beyond a steady pile's drift, however slow), and "
         "|outflow - inflow| < T + " +
         z +
         " s_diff. With inflow.fixed_n reached in the window the count is held: dense when the "
         "pile above the exit is at least " +
         fmt("%g", r.dense_pile_height_m) + " m, else undecided. Anything else: undecided.";
}

Classification classify(const RunSeries& run, const ClassifierRule& rule) {
  check_rule(rule);
  Classification c;
  c.window_to_s = run.duration_s;
  c.window_from_s = rule.window_start_fraction * run.duration_s;
  c.final_count = run.count.empty() ? 0 : run.count.back();
  const double tolerance = rule.growth_tolerance_fraction * run.target_inflow_per_s;
  const double span = c.window_to_s - c.window_from_s;
  const auto blocks = static_cast<std::size_t>(rule.blocks);
  const double block_s = span / static_cast<double>(blocks);

  if (run.fixed_n > 0)
    for (std::size_t i = 0; i < run.count.size(); ++i)
      if (run.count[i] >= static_cast<double>(run.fixed_n)) {
        c.fixed_n_reached_s = run.count_time_s[i];
        break;
      }

  // Block means of the count, block rates of outflow and inflow.
  std::vector<double> tm(blocks, 0), nm(blocks, 0), out(blocks, 0), in(blocks, 0);
  std::vector<std::size_t> samples(blocks, 0);
  for (std::size_t i = 0; i < run.count_time_s.size(); ++i) {
    const double t = run.count_time_s[i];
    if (t < c.window_from_s || t > c.window_to_s) continue;
    const auto k = std::min(blocks - 1, static_cast<std::size_t>((t - c.window_from_s) / block_s));
    tm[k] += t, nm[k] += run.count[i], ++samples[k];
  }
  for (double t : run.outflow_time_s) {
    if (t < c.window_from_s || t >= c.window_to_s) continue;
    out[std::min(blocks - 1, static_cast<std::size_t>((t - c.window_from_s) / block_s))] +=
        1 / block_s;
  }
  for (std::size_t k = 0; k < blocks; ++k) {
    const double a = c.window_from_s + static_cast<double>(k) * block_s, b = a + block_s;
    in[k] = (value_at(run.inserted_time_s, run.inserted, b) -
             value_at(run.inserted_time_s, run.inserted, a)) /
            block_s;
  }
  const std::size_t fewest = *std::min_element(samples.begin(), samples.end());
  if (!(span > 0) || fewest < static_cast<std::size_t>(rule.min_samples_per_block)) {
    c.reason = "the window " + fmt("%.4g", c.window_from_s) + "-" + fmt("%.4g", c.window_to_s) +
               " s holds " + std::to_string(fewest) + " particle-count samples in its thinnest " +
               "block, fewer than " + std::to_string(rule.min_samples_per_block) +
               ": run longer or sample the count more often (observers.count_interval_s)";
    return c;
  }
  for (std::size_t k = 0; k < blocks; ++k) {
    tm[k] /= static_cast<double>(samples[k]);
    nm[k] /= static_cast<double>(samples[k]);
  }
  c.growth = slope_and_error(tm, nm);
  c.outflow = mean_and_error(out);
  c.inflow = mean_and_error(in);
  const double z = rule.z;
  const std::string growth_text = "the count grows at " + rate_text(c.growth);
  const std::string tol_text = fmt("%.4g", tolerance) + " /s";

  if (c.fixed_n_reached_s && *c.fixed_n_reached_s <= c.window_to_s) {
    const std::string held = "fixed N = " + std::to_string(run.fixed_n) +
                             " reached at t = " + fmt("%.4g", *c.fixed_n_reached_s) +
                             " s, so the count is held";
    if (run.pile_height_m && *run.pile_height_m >= rule.dense_pile_height_m) {
      c.state = FlowState::dense;
      c.reason = held + "; the pile above the exit stands " + fmt("%.3g", *run.pile_height_m) +
                 " m, at least " + fmt("%g", rule.dense_pile_height_m) + " m";
    } else {
      c.reason =
          held + " and " +
          (run.pile_height_m ? "the pile above the exit stands " + fmt("%.3g", *run.pile_height_m) +
                                   " m, below " + fmt("%g", rule.dense_pile_height_m) + " m"
                             : std::string("no frame measured the pile"));
    }
    return c;
  }

  if (c.growth.value - z * c.growth.error > tolerance) {
    c.state = FlowState::dense;
    c.reason = growth_text + ", above " + tol_text + " by more than " + fmt("%g", z) +
               " errors (outflow " + rate_text(c.outflow) + ")";
    return c;
  }
  const double queue_growth = (value_at(run.queue_time_s, run.queue, c.window_to_s) -
                               value_at(run.queue_time_s, run.queue, c.window_from_s)) /
                              span;
  if (queue_growth > tolerance &&
      c.outflow.value < run.target_inflow_per_s - tolerance - z * c.outflow.error) {
    const std::string blocked = "the inflow cannot place its grains (its queue grows at " +
                                fmt("%.4g", queue_growth) + " /s) and the outflow " +
                                rate_text(c.outflow) + " is below the target inflow " +
                                fmt("%.4g", run.target_inflow_per_s) + " /s";
    // Dense when the pile has filled the channel up to the band; with a low pile the band
    // itself cannot take the rate, and the exit was never asked to pass it.
    if (run.pile_height_m && *run.pile_height_m < rule.dense_pile_height_m) {
      c.reason = blocked + ", but the pile above the exit stands " +
                 fmt("%.3g", *run.pile_height_m) + " m, below " +
                 fmt("%g", rule.dense_pile_height_m) +
                 " m: the insertion band, not the exit, limits the flow (raise "
                 "inflow.band_height_m or lower inflow.rate_per_s)";
      return c;
    }
    c.state = FlowState::dense;
    c.reason = blocked;
    return c;
  }
  const double balance = c.outflow.value - c.inflow.value;
  const double balance_error = std::hypot(c.outflow.error, c.inflow.error);
  const bool within_tolerance = std::abs(c.growth.value) + z * c.growth.error < tolerance;
  // One-sided: a count that falls has an exit that passes more than the inflow, so the pile
  // drains; one that rises, however slowly, may be a channel filling (sitting 21: 26 +- 2 /s at
  // 5 s, inside a 60 /s tolerance, was a pile that filled the channel by 11 s).
  const double drift = rule.drift_fraction * run.target_inflow_per_s;
  const bool filling = c.growth.value > z * c.growth.error && c.growth.value > drift;
  const bool steady = within_tolerance && !filling;
  const bool balanced = std::abs(balance) < tolerance + z * balance_error;
  if (steady && balanced) {
    c.state = FlowState::dilute;
    c.reason = growth_text + ", within " + tol_text + " by more than " + fmt("%g", z) +
               " errors; outflow " + rate_text(c.outflow) + " matches the inflow " +
               rate_text(c.inflow);
    return c;
  }
  if (within_tolerance && filling)
    c.reason = growth_text + ": inside " + tol_text + " but more than " + fmt("%g", z) +
               " errors above zero and above a steady pile's drift of " + fmt("%.3g", drift) +
               " /s, so the channel may be filling slowly; a longer run will tell";
  else if (steady)
    c.reason = growth_text + " (steady) but the outflow " + rate_text(c.outflow) +
               " differs from the achieved inflow " + rate_text(c.inflow) + " by more than " +
               tol_text + " + " + fmt("%g", z) + " errors: grains lost or the inflow blocked";
  else
    c.reason = growth_text + ": neither above " + tol_text + " by " + fmt("%g", z) +
               " errors (dense) nor within it by " + fmt("%g", z) +
               " errors (dilute); a longer run will tell";
  return c;
}

}  // namespace granflow::study

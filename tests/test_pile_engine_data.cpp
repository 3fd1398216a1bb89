// The paper's result from the stored engine study (data/results/pile_calibration): the
// pile-height model calibrated on the exit states of engine runs at D = 18 mm must give a
// critical exit size that falls as the arrival speed grows (Huang et al. 2006, Fig. 4), and
// must agree with the independent, model-light estimate from the measured peak flux.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "theory/pile_calibration.hpp"
#include "theory/table.hpp"

using namespace granflow::theory;

namespace {

struct Study {
  std::vector<PileSample> samples;
  double peak_flux_per_s = 0, peak_se_per_s = 0;  // largest 2.5 mm bin mean of the flux
};

// Frames from t = 0.35 s (after the first grains reach the exit), as the README's commands.
Study read_study(int v0) {
  const Table t =
      read_csv(std::string(GRANFLOW_SOURCE_DIR) + "/data/results/pile_calibration/samples_D18_v" +
               std::to_string(v0) + ".csv");
  const auto& time = t.column("time_s");
  const auto& h = t.column("pile_height_m");
  const auto& flux = t.column("direct_flux_per_s");
  Study s;
  std::vector<std::vector<double>> bins;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    if (time[r] < 0.35) continue;
    s.samples.push_back(
        {h[r], t.column("n_per_m2")[r], t.column("u_m_s")[r], t.column("sigma_m_s")[r]});
    const auto b = static_cast<std::size_t>(h[r] / 2.5e-3);
    if (b >= bins.size()) bins.resize(b + 1);
    bins[b].push_back(flux[r]);
  }
  for (const auto& bin : bins) {
    if (bin.size() < 10) continue;
    double sum = 0, sum2 = 0;
    for (double q : bin) sum += q;
    const double mean = sum / static_cast<double>(bin.size());
    for (double q : bin) sum2 += (q - mean) * (q - mean);
    if (mean > s.peak_flux_per_s) {
      s.peak_flux_per_s = mean;
      s.peak_se_per_s =
          std::sqrt(sum2 / static_cast<double>(bin.size() - 1) / static_cast<double>(bin.size()));
    }
  }
  return s;
}

}  // namespace

TEST(PileEngineData, CriticalSizeFallsWithArrivalSpeed) {
  const double exit = 0.018, inflow = 3000;
  // v0 = 0, 2, 4 m/s: arrival sqrt(v0^2 + 2 g L) over the 300 mm channel.
  const int v0[] = {0, 2, 4};
  const double arrival[] = {2.42, 3.14, 4.68};
  std::vector<CriticalSize> model(3);
  for (int k = 0; k < 3; ++k) {
    const Study s = read_study(v0[k]);
    ASSERT_GT(s.samples.size(), 500u);
    const PileCalibration cal = calibrate_pile(s.samples, exit, arrival[k]);
    EXPECT_GE(cal.bins, 10u);
    model[k] = critical_exit_size_with_error(cal, inflow, arrival[k], 2.5e-3, 0.059);
    // The measured peak carried to other exits as D^{3/2} (cmd_fit_pile.cpp); the largest bin
    // mean is biased up by about its standard error, so this estimate sits low. The model must
    // lie within 20% above it: its one-hump speed law rounds the measured peak off (the model's
    // Q_max is 5-18% below the peak on these runs, so its d_c is 4-14% above).
    const double d_peak = exit * std::pow(inflow / s.peak_flux_per_s, 2.0 / 3.0);
    EXPECT_GT(model[k].d_c_m, 0.98 * d_peak) << "v0 = " << v0[k];
    EXPECT_LT(model[k].d_c_m, 1.20 * d_peak) << "v0 = " << v0[k];
  }
  // Falling with speed at every step (on these runs by 2.2 and 5.0 combined standard errors),
  // and from v0 = 0 to 4 m/s by more than five.
  for (int k = 0; k + 1 < 3; ++k)
    EXPECT_GT(model[k].d_c_m, model[k + 1].d_c_m)
        << "d_c " << model[k].d_c_m << " m at v0 = " << v0[k] << ", " << model[k + 1].d_c_m
        << " m at v0 = " << v0[k + 1];
  EXPECT_GT(model[0].d_c_m - model[2].d_c_m, 5 * std::hypot(model[0].sigma_m, model[2].sigma_m));
}

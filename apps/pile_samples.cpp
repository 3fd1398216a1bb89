#include "apps/pile_samples.hpp"

#include <algorithm>
#include <cmath>

#include "apps/app_util.hpp"
#include "theory/table.hpp"

namespace granflow::app {

boost::program_options::options_description exit_region_options(cg::ExitRegion& region) {
  boost::program_options::options_description o("exit region");
  o.add_options()("x-centre", with_default(&region.x_centre_m, region.x_centre_m),
                  "exit centre, m (paper's channel: W/2)")(
      "plate-y", with_default(&region.plate_y_m, region.plate_y_m), "height of the bottom plate, m")(
      "band", with_default(&region.band_height_m, region.band_height_m),
      "height of the exit band where n, u, sigma are measured, m")(
      "column", with_default(&region.column_height_m, region.column_height_m),
      "height of the column whose grains make the pile height, m")(
      "dense-fraction", with_default(&region.dense_area_fraction, region.dense_area_fraction),
      "area fraction that converts the column count to a height (discs' rcp, Berryman 1983)");
  return o;
}

void add_pile_samples(const std::string& path, bool samples_csv, const cg::ExitRegion& region,
                      const cg::ReaderOptions& reader, double from_s, PileSampleSet& out) {
  auto keep = [&out](const cg::ExitSample& s) {
    out.kept.push_back(s);
    out.samples.push_back({s.pile_height_m, s.n_per_m2, s.u_m_s, s.sigma_m_s});
  };
  if (samples_csv) {
    const theory::Table t = theory::read_csv(path);
    const auto &time = t.column("time_s"), &h = t.column("pile_height_m"),
               &n = t.column("n_per_m2"), &u = t.column("u_m_s"), &sig = t.column("sigma_m_s"),
               &flux = t.column("direct_flux_per_s");
    for (std::size_t r = 0; r < t.rows(); ++r) {
      if (time[r] < from_s) continue;
      ++out.frames;
      cg::ExitSample s;
      s.time_s = time[r];
      s.pile_height_m = h[r];
      s.n_per_m2 = n[r];
      s.u_m_s = u[r];
      s.sigma_m_s = sig[r];
      s.direct_flux_per_s = flux[r];
      keep(s);
    }
    return;
  }
  auto trajectory = cg::open_trajectory(path, reader);
  cg::Frame f;
  while (trajectory->next(f)) {
    if (f.time_s < from_s) continue;
    ++out.frames;
    if (const auto s = cg::sample_exit(f, region))
      keep(*s);
    else
      ++out.skipped;
  }
}

MeasuredPeak measured_peak_flux(const std::vector<cg::ExitSample>& kept, double bin_m,
                                std::size_t min_frames) {
  std::vector<double> sum, sum2, count;
  for (const auto& s : kept) {
    const auto b = static_cast<std::size_t>(s.pile_height_m / bin_m);
    if (b >= sum.size()) {
      sum.resize(b + 1, 0.0);
      sum2.resize(b + 1, 0.0);
      count.resize(b + 1, 0.0);
    }
    sum[b] += s.direct_flux_per_s;
    sum2[b] += s.direct_flux_per_s * s.direct_flux_per_s;
    count[b] += 1;
  }
  MeasuredPeak m;
  std::size_t peak_bin = 0, last_bin = 0;
  for (std::size_t b = 0; b < sum.size(); ++b) {
    if (count[b] < static_cast<double>(min_frames)) continue;
    last_bin = b;
    const double mean = sum[b] / count[b];
    if (mean > m.flux_per_s) {
      m.found = true;
      m.flux_per_s = mean;
      peak_bin = b;
      m.h_m = (static_cast<double>(b) + 0.5) * bin_m;
      const double var = (sum2[b] - count[b] * mean * mean) / (count[b] - 1);
      m.error_per_s = std::sqrt(std::max(var, 0.0) / count[b]);
    }
  }
  m.at_edge = m.found && peak_bin == last_bin;
  return m;
}

}  // namespace granflow::app

#include "apps/pile_samples.hpp"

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

}  // namespace granflow::app

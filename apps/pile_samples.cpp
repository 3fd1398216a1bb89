#include "apps/pile_samples.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "apps/app_util.hpp"
#include "theory/table.hpp"

namespace granflow::app {

boost::program_options::options_description exit_region_options(cg::ExitRegion& region) {
  boost::program_options::options_description o("exit region");
  o.add_options()("x-centre", boost::program_options::value<double>(&region.x_centre_m),
                  "exit centre, m (default: the trajectory's channel record; required for a "
                  "file without one)")(
      "plate-y", with_default(&region.plate_y_m, region.plate_y_m),
      "height of the bottom plate, m (default: the trajectory's channel record, else 0)")(
      "band", boost::program_options::value<double>(&region.band_height_m),
      "height of the exit band where n, u, sigma are measured, m (default: two grain diameters, "
      "4 times the largest radius in a trajectory's first frame with grains)")(
      "column", with_default(&region.column_height_m, region.column_height_m),
      "height of the column whose grains make the pile height, m")(
      "dense-fraction", with_default(&region.dense_area_fraction, region.dense_area_fraction),
      "area fraction that converts the column count to a height (discs' rcp, Berryman 1983)");
  return o;
}

RegionGiven region_given(const boost::program_options::variables_map& vm) {
  RegionGiven g;
  // with_default options are always in the map: given means not defaulted.
  auto given = [&](const char* name) { return vm.count(name) && !vm[name].defaulted(); };
  g.exit_width = given("exit-width");
  g.x_centre = given("x-centre");
  g.plate_y = given("plate-y");
  g.band = given("band");
  return g;
}

namespace {

// The region for one file: the options given, the rest from the file's channel record.
cg::ExitRegion region_for(const std::string& path, const cg::TrajectoryReader* trajectory,
                          cg::ExitRegion r, const RegionGiven& given) {
  const auto channel = trajectory ? trajectory->channel() : std::nullopt;
  if (!channel) {
    if (!given.exit_width)
      throw std::invalid_argument("'" + path + "' records no channel (" +
                                  (trajectory ? "a LAMMPS dump without the DUMP.granflow of "
                                                "granflow export lammps beside it, or a "
                                                "trajectory written before 2026-12"
                                              : "a samples CSV") +
                                  "): give the exit width (" + given.exit_option + ")");
    if (trajectory && !given.x_centre)
      throw std::invalid_argument("'" + path +
                                  "' records no channel: give the exit centre (--x-centre)");
    return r;
  }
  const std::string source = "'" + path + "'";
  if (given.exit_width)
    io::check_agrees(given.exit_option.c_str(), r.exit_width_m, "exit width (m)",
                     channel->exit_width_m(), source);
  if (given.x_centre)
    io::check_agrees("--x-centre", r.x_centre_m, "exit centre (m)", channel->exit_centre_x_m(),
                     source);
  if (given.plate_y)
    io::check_agrees("--plate-y", r.plate_y_m, "exit plane (m)", channel->exit_plane_y_m, source);
  const cg::ExitRegion recorded = cg::exit_region(*channel);
  r.exit_width_m = recorded.exit_width_m;
  r.x_centre_m = recorded.x_centre_m;
  r.plate_y_m = recorded.plate_y_m;
  r.tube = recorded.tube;
  r.z_centre_m = recorded.z_centre_m;
  return r;
}

void join_exit(const std::string& path, double exit_width_m, bool tube, PileSampleSet& out) {
  if (out.exit_width_m > 0 && tube != out.tube)
    throw std::invalid_argument("'" + path + "' is " + (tube ? "" : "not ") +
                                "over a tube's orifice where the files before it are " +
                                (out.tube ? "" : "not") + ": one calibration needs one geometry");
  out.tube = tube;
  if (out.exit_width_m > 0 && std::abs(out.exit_width_m - exit_width_m) > 1e-9 * exit_width_m) {
    std::ostringstream o;
    o << "'" << path << "' has an exit of " << exit_width_m << " m where the files before it have "
      << out.exit_width_m << " m: one calibration needs one exit (fit pile-exits takes several)";
    throw std::invalid_argument(o.str());
  }
  out.exit_width_m = exit_width_m;
}

}  // namespace

void add_pile_samples(const std::string& path, bool samples_csv, const cg::ExitRegion& region,
                      const RegionGiven& given, const cg::ReaderOptions& reader, double from_s,
                      PileSampleSet& out) {
  auto keep = [&out](const cg::ExitSample& s) {
    out.kept.push_back(s);
    out.samples.push_back({s.pile_height_m, s.n_per_m2, s.u_m_s, s.sigma_m_s});
  };
  if (samples_csv) {
    join_exit(path, region_for(path, nullptr, region, given).exit_width_m, region.tube, out);
    const theory::Table t = theory::read_csv(path);
    const char* density = density_column(out.dimension());
    if (!out.tube && t.has(density_column(3)))
      throw std::invalid_argument("'" + path + "' holds " + density_column(3) +
                                  ", the samples of a tube's orifice: give --tube");
    if (out.tube && !t.has(density) && t.has(density_column(2)))
      density = density_column(2);  // written before the column was named by dimension
    const auto &time = t.column("time_s"), &h = t.column("pile_height_m"), &n = t.column(density),
               &u = t.column("u_m_s"), &sig = t.column("sigma_m_s"),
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
  cg::ExitRegion r = region_for(path, trajectory.get(), region, given);
  join_exit(path, r.exit_width_m, r.tube, out);
  bool band_known = given.band;
  cg::Frame f;
  while (trajectory->next(f)) {
    if (!band_known && f.size() > 0) {
      r.band_height_m =
          cg::exit_band_for_radius(*std::max_element(f.radius.begin(), f.radius.end()));
      band_known = true;
    }
    if (band_known) out.band_height_m = r.band_height_m;
    if (f.time_s < from_s) continue;
    ++out.frames;
    if (const auto s = cg::sample_exit(f, r))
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

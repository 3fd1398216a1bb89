// granflow fit pile TRAJECTORY... --exit-width D --speed V [--inflow Q] ...
//   samples the state just above the exit in every frame (coarsegrain/exit_sampler.hpp),
//   fits the pile-height model's exit laws n(h), u(h), sigma(h) (theory/pile_calibration.hpp),
//   checks the effusion closure against the directly measured flux, and with --inflow gives
//   the critical exit size with its propagated uncertainty.
#include <boost/program_options.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "apps/app_util.hpp"
#include "apps/fit_legend.hpp"
#include "apps/pile_samples.hpp"
#include "apps/subcommands.hpp"
#include "coarsegrain/exit_sampler.hpp"
#include "theory/pile_calibration.hpp"
#include "theory/table.hpp"

namespace po = boost::program_options;
using namespace granflow::theory;

namespace granflow::app {

namespace {

void print_fit(const FitResult& f, bool json, bool last) {
  if (json) {
    std::printf("    \"%s\": {", f.model.c_str());
    for (std::size_t i = 0; i < f.values.size(); ++i)
      std::printf("%s\"%s\": [%.17g, %s]", i ? ", " : "", f.names[i].c_str(), f.values[i],
                  json_number(f.errors[i]).c_str());
    std::printf(", \"chi2_per_dof\": %.17g}%s\n", f.chi2_per_dof, last ? "" : ",");
    return;
  }
  std::printf("  %s\n   ", f.model.c_str());
  for (std::size_t i = 0; i < f.values.size(); ++i)
    if (std::isfinite(f.errors[i]))
      std::printf(" %s = %.5g +- %.2g", f.names[i].c_str(), f.values[i], f.errors[i]);
    else
      std::printf(" %s = %.5g (not determined by the samples)", f.names[i].c_str(), f.values[i]);
  if (f.weighted)
    std::printf("   (chi^2/dof %.3g)\n", f.chi2_per_dof);
  else
    std::printf("   (rms residual %.3g)\n", std::sqrt(f.chi2_per_dof));
}

// An error in mm, or why there is none: a law's parameter the samples do not determine makes
// the propagated error infinite (theory/fit.hpp).
std::string mm_or_undetermined(double sigma_m) {
  if (!std::isfinite(sigma_m)) return "(error not determined: a fitted parameter is not)";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f mm", sigma_m * 1e3);
  return b;
}

}  // namespace

int cmd_fit_pile(int argc, char** argv) {
  po::options_description opts("granflow fit pile options");
  cg::ExitRegion region;
  cg::ReaderOptions ro;
  double speed = -1, from = 0, inflow = 0, d_lo = 2.5e-3, d_hi = 0.059;
  std::string samples_csv, plot_png;
  PileFitOptions fit_options;
  opts.add_options()("help,h", "this help")("trajectory", po::value<std::vector<std::string>>(),
                                            "granflow H5MD files or LAMMPS dumps (runs at "
                                            "different inflows give different pile heights)")(
      "exit-width", po::value<double>(&region.exit_width_m),
      "exit width D, m (default: the trajectories' channel record, or for a LAMMPS dump the "
      "DUMP.granflow that granflow export lammps writes; required for other dumps and for "
      "--samples)")("speed", po::value<double>(&speed),
                    "arrival speed at the exit, m/s (required; paper: sqrt(v0^2 + 2 g L))")(
      "from", with_default(&from, 0), "skip frames before this time, s")(
      "inflow", po::value<double>(&inflow), "Q_in, grains/s: also give d_c with its error")(
      "d-min", with_default(&d_lo, d_lo), "d_c search bracket, m")(
      "d-max", with_default(&d_hi, d_hi), "d_c search bracket, m")(
      "samples-csv", po::value<std::string>(&samples_csv), "write the per-frame samples")(
      "plot", po::value<std::string>(&plot_png),
      "PNG of n, u, sigma and the flux against h with the fitted laws (scripts/plot_pile.py)")(
      "samples", po::value<std::vector<std::string>>(),
      "read per-frame samples written by --samples-csv instead of trajectories (repeatable; "
      "--from, --band and the region options then do not apply)")(
      "bin-width", with_default(&fit_options.bin_width_m, fit_options.bin_width_m),
      "fit the laws to bin means of this width in h, m (0: to the frames themselves)")(
      "min-bin-frames",
      po::value<std::size_t>(&fit_options.min_bin_frames)
          ->default_value(fit_options.min_bin_frames),
      "frames a bin needs to be fitted and to count for the measured peak")(
      "tube", "--samples: the samples were taken over a tube's circular orifice (3D)")(
      "dt", po::value<double>(&ro.dump_dt_s),
      "LAMMPS dumps: time step, s (default: from DUMP.granflow, when there is one)")(
      "json", "machine-readable output");
  po::positional_options_description pos;
  pos.add("trajectory", -1);
  opts.add(exit_region_options(region));
  po::variables_map vm;
  if (!parse_command_line(argc, argv, opts, pos, vm, "granflow fit pile")) return 2;
  if (vm.count("help") || (!vm.count("trajectory") && !vm.count("samples")) || !vm.count("speed")) {
    std::cout << "usage: granflow fit pile TRAJECTORY... --speed V [--exit-width D] [--inflow Q]\n"
                 "       granflow fit pile --samples S.csv... --exit-width D --speed V ...\n\n"
              << opts;
    return vm.count("help") ? 0 : 2;
  }
  if (!(speed >= 0)) {
    std::cerr << "granflow fit pile: --speed must be >= 0 m/s, got " << speed << "\n";
    return 2;
  }
  const bool json = vm.count("json");
  // 2D, or 3D over a tube's orifice: the dimension from the data (a 2D LAMMPS dump still carries
  // z columns, constant, with vz = 0).
  ro.dimension = 0;
  region.tube = vm.count("tube") > 0;
  try {
    PileSampleSet set;
    for (const char* key : {"samples", "trajectory"})
      if (vm.count(key))
        for (const std::string& path : vm[key].as<std::vector<std::string>>())
          add_pile_samples(path, std::string(key) == "samples", region, region_given(vm), ro, from,
                           set);
    region.exit_width_m = set.exit_width_m;
    const std::vector<PileSample>& samples = set.samples;
    const std::vector<cg::ExitSample>& kept = set.kept;
    const std::size_t frames = set.frames, skipped = set.skipped;
    auto write_samples = [&](const std::string& path) {
      std::ofstream out(path);
      out.precision(10);  // enough for --samples to give the fits back
      out << "time_s,pile_height_m,column_grains,band_grains," << density_column(set.dimension())
          << ",u_m_s,sigma_m_s,direct_flux_per_s,effusion_flux_per_s\n";
      for (const auto& s : kept)
        out << s.time_s << "," << s.pile_height_m << "," << s.column_grains << "," << s.band_grains
            << "," << s.n_per_m2 << "," << s.u_m_s << "," << s.sigma_m_s << ","
            << s.direct_flux_per_s << ","
            << effusion_flux(s.n_per_m2, exit_measure(set.dimension(), region.exit_width_m),
                             s.u_m_s, s.sigma_m_s)
            << "\n";
      if (!out) throw std::runtime_error("cannot write " + path);
    };
    if (!samples_csv.empty()) write_samples(samples_csv);
    PileParameters start;
    start.dimension = set.dimension();
    const PileCalibration cal =
        calibrate_pile(samples, region.exit_width_m, speed, start, fit_options);
    int plot_rc = 0;
    if (!plot_png.empty()) {
      // Beside the PNG, what it draws: the frames (PNG.samples.csv) and the fitted laws sampled
      // over the frames' pile heights (PNG.curves.csv), so the script only draws.
      const std::string csv = samples_csv.empty() ? plot_png + ".samples.csv" : samples_csv;
      if (samples_csv.empty()) write_samples(csv);
      const std::string curves = plot_png + ".curves.csv";
      {
        double h_max = 0;
        for (const auto& s : samples) h_max = std::max(h_max, s.h_m);
        std::ofstream c(curves);
        c.precision(17);
        // The laws' legends first, as comment lines the script reads.
        c << "# n: " << fit_legend(cal.density) << "\n# u: " << fit_legend(cal.speed)
          << "\n# sigma: " << fit_legend(cal.spread) << "\n";
        c << "pile_height_m," << density_column(set.dimension()) << ",u_m_s,sigma_m_s,flux_per_s\n";
        for (int k = 0; k <= 200; ++k) {
          const double h = h_max * k / 200.0;
          const PileState st = pile_state(cal.parameters, h, region.exit_width_m, speed);
          c << h << "," << st.n_per_m2 << "," << st.u_m_s << "," << st.sigma_m_s << ","
            << dilute_flux(cal.parameters, h, region.exit_width_m, speed) << "\n";
        }
      }
      std::ostringstream args;
      args << "'" << csv << "' '" << curves << "' '" << plot_png << "' " << region.exit_width_m
           << " " << speed << " " << set.dimension();
      plot_rc = run_script_beside_executable("plot_pile.py", args.str() + " >/dev/null");
      if (plot_rc != 0)
        std::cerr << "granflow fit pile: the plot was not written (plot_pile.py failed)\n";
    }
    // The effusion closure, frame by frame: flux predicted from the frame's (n, u, sigma) over
    // the measured downward flux, summed over frames (a ratio of totals, robust to empty frames).
    double predicted = 0, measured = 0;
    const double h_lo = cal.h_min_m, h_hi = cal.h_max_m;
    for (const auto& s : kept) {
      predicted += effusion_flux(s.n_per_m2, exit_measure(set.dimension(), region.exit_width_m),
                                 s.u_m_s, s.sigma_m_s);
      measured += s.direct_flux_per_s;
    }
    const double closure = predicted / measured;
    const MeasuredPeak peak_found = measured_peak_flux(kept);
    const double peak = peak_found.flux_per_s, peak_h = peak_found.h_m,
                 peak_se = peak_found.error_per_s;
    const bool peak_at_edge = peak_found.at_edge;
    // A model-light estimate of d_c: the measured peak carried to other exits as D^(3/2) (a
    // flux n D u with u ~ sqrt(g D) at a fixed exit state, as the floor law and 2D Beverloo
    // scale; through an orifice n pi D^2/4 u: D^(5/2), 3D Beverloo's); the peak's standard error
    // carries over with the inverse exponent. The largest of the bin means is biased upwards by
    // their noise, by about one standard error.
    const bool have_peak = peak_found.found;
    const double inverse_exponent = set.tube ? 2.0 / 5.0 : 2.0 / 3.0;
    const double d_peak =
        have_peak ? region.exit_width_m * std::pow(inflow / peak, inverse_exponent) : 0;
    const double d_peak_se = d_peak * inverse_exponent * peak_se / peak;
    const PileParameters& p = cal.parameters;
    const auto [model_max, model_max_sampled] = calibrated_maximum(cal);
    CriticalSize dc;
    if (vm.count("inflow")) dc = critical_exit_size_with_error(cal, inflow, speed, d_lo, d_hi);
    if (peak_at_edge)
      std::fprintf(stderr,
                   "granflow fit pile: warning: the measured flux is largest in the highest "
                   "sampled bin (h = %.1f mm): the piles did not grow past the maximum, so %.0f "
                   "grains/s is a lower bound of Q_max\n",
                   peak_h * 1e3, peak);
    if (!model_max_sampled)
      std::fprintf(stderr,
                   "granflow fit pile: warning: the model's maximum (h = %.1f mm) lies outside "
                   "the sampled pile heights %.1f - %.1f mm: the samples do not determine it, "
                   "and d_c from it is not a result\n",
                   model_max.h_at_max_m * 1e3, h_lo * 1e3, h_hi * 1e3);
    if (json) {
      std::printf(
          "{\n  \"exit_width_m\": %.17g, \"arrival_m_s\": %.17g, \"band_m\": %s,\n  "
          "\"frames\": %zu, \"skipped\": %zu, \"bins_fitted\": %zu, \"h_range_m\": [%.17g, "
          "%.17g],\n",
          region.exit_width_m, speed,
          set.band_height_m > 0 ? json_number(set.band_height_m).c_str() : "null", frames, skipped,
          cal.bins, h_lo, h_hi);
      std::printf("  \"effusion_over_direct_flux\": %.17g,\n  \"fits\": {\n", closure);
      print_fit(cal.density, true, false);
      print_fit(cal.speed, true, false);
      print_fit(cal.spread, true, true);
      std::printf(
          "  },\n  \"c\": %.17g, \"q_max_per_s\": %.17g, \"h_at_max_m\": %.17g, "
          "\"measured_peak_flux_per_s\": %.17g, \"measured_peak_se_per_s\": %.17g, "
          "\"measured_peak_h_m\": %.17g,\n  \"measured_peak_at_edge\": %s, "
          "\"model_max_within_samples\": %s",
          p.c, model_max.q_max_per_s, model_max.h_at_max_m, peak, peak_se, peak_h,
          peak_at_edge ? "true" : "false", model_max_sampled ? "true" : "false");
      if (vm.count("inflow"))
        std::printf(
            ",\n  \"critical_exit_m\": %.17g, \"critical_exit_sigma_m\": %s,\n"
            "  \"critical_exit_from_peak_m\": %.17g, "
            "\"critical_exit_from_peak_sigma_m\": %.17g",
            dc.d_c_m, json_number(dc.sigma_m).c_str(), have_peak ? d_peak : -1.0,
            have_peak ? d_peak_se : -1.0);  // -1: no estimate
      std::printf("\n}\n");
      return plot_rc != 0 ? 1 : 0;
    }
    char band_text[48] = "";
    if (set.band_height_m > 0)
      std::snprintf(band_text, sizeof band_text, ", %.3g mm tall", set.band_height_m * 1e3);
    std::printf(
        "pile calibration: %zu frames from t = %g s, %zu skipped (fewer than %zu grains in the "
        "exit band%s); pile height %.2f - %.2f mm\n",
        frames, from, skipped, region.min_band_grains, band_text, h_lo * 1e3, h_hi * 1e3);
    if (cal.bins > 0)
      std::printf(
          "laws fitted to the means of %zu bins of h (%.2g mm wide, at least %zu frames each), "
          "weighted by their standard errors\n",
          cal.bins, fit_options.bin_width_m * 1e3, fit_options.min_bin_frames);
    else
      std::printf("laws fitted to the frames themselves (fewer than 5 bins of h qualify)\n");
    print_fit(cal.density, false, false);
    print_fit(cal.speed, false, false);
    print_fit(cal.spread, false, true);
    std::printf(
        "effusion closure: flux from (n, u, sigma) / measured downward flux = %.3f over the "
        "frames\n",
        closure);
    std::printf(
        "maximum dilute flux at D = %g mm: model %.0f grains/s at h = %.1f mm; measured (2.5 mm "
        "bins of h) %.0f +- %.0f grains/s at h = %.1f mm\n",
        region.exit_width_m * 1e3, model_max.q_max_per_s, model_max.h_at_max_m * 1e3, peak, peak_se,
        peak_h * 1e3);
    std::printf(
        "as model parameters: granflow predict critical --speed %g --n-sat %.6g --h-n %.6g --a "
        "%.6g --h-u %.6g --c %.6g --b %.6g --h-r %.6g --h-d %.6g --s %.6g --h-s %.6g "
        "--sigma-floor %.6g --a-p %.6g --h-p %.6g\n",
        speed, p.n_sat_per_m2, p.h_n_m, p.a, p.h_u_m, p.c, p.b, p.h_r_m, p.h_d_m, p.s, p.h_s_m,
        p.sigma_floor_m_s, p.a_p, p.h_p_m);
    if (vm.count("inflow"))
      std::printf(
          "critical exit size d_c = %.3f mm +- %s for Q_in = %g grains/s (the laws as measured "
          "at D = %g mm, carried to other D by the model: n and the decays independent of D, the "
          "floor and the pile-driven drift as sqrt(g D))\n",
          dc.d_c_m * 1e3, mm_or_undetermined(dc.sigma_m).c_str(), inflow,
          region.exit_width_m * 1e3);
    if (!have_peak)
      std::printf("measured peak: no 2.5 mm bin of h holds 10 frames; no estimate from it\n");
    if (vm.count("inflow") && have_peak)
      std::printf(
          "from the measured peak alone, carried as D^(%s): d_c = %.2f +- %.2f mm (biased low by "
          "about the peak's standard error)\n",
          set.tube ? "5/2" : "3/2", d_peak * 1e3, d_peak_se * 1e3);
    return plot_rc != 0 ? 1 : 0;
  } catch (const cg::TrajectoryError& e) {
    std::cerr << "granflow fit pile: " << e.what() << "\n";
    return 2;
  } catch (const TableError& e) {
    std::cerr << "granflow fit pile: " << e.what() << "\n";
    return 2;
  } catch (const FitRefused& e) {
    std::cerr << "granflow fit pile: refused: " << e.what() << "\n";
    return 4;
  } catch (const std::invalid_argument& e) {  // an option that disagrees with the files
    std::cerr << "granflow fit pile: " << e.what() << "\n";
    return 2;
  } catch (const std::domain_error& e) {
    std::cerr << "granflow fit pile: " << e.what() << "\n";
    return 4;
  } catch (const std::runtime_error& e) {  // a file that cannot be written
    std::cerr << "granflow fit pile: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace granflow::app

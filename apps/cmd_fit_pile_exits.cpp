// granflow fit pile-exits --speed V --inflow Q --exit D:FILE[,FILE...] --exit D:FILE... ...
//   calibrates the pile-height model at each exit (as `granflow fit pile`), and gives d_c from
//   the model's maximum at each calibrated exit, interpolated between exits as a power law
//   (theory/pile_exits.hpp), so no calibration is carried to other exits.
#include <boost/program_options.hpp>
#include <cstdio>
#include <iostream>

#include "apps/app_util.hpp"
#include "apps/pile_samples.hpp"
#include "apps/subcommands.hpp"
#include "theory/pile_exits.hpp"
#include "theory/table.hpp"

namespace po = boost::program_options;
using namespace granflow::theory;

namespace granflow::app {

namespace {

struct ExitFiles {
  double exit_m = 0;
  std::vector<std::string> files;
};

// "0.018:a.h5,b.csv" -> {0.018, {a.h5, b.csv}}; throws std::invalid_argument naming the value.
ExitFiles parse_exit(const std::string& text) {
  const auto colon = text.find(':');
  ExitFiles e;
  std::size_t used = 0;
  try {
    e.exit_m = std::stod(text.substr(0, colon), &used);
  } catch (const std::exception&) {
    used = std::string::npos;
  }
  if (colon == std::string::npos || used != colon || !(e.exit_m > 0))
    throw std::invalid_argument("--exit '" + text +
                                "': expected D:FILE[,FILE...] with the exit width D > 0 in m");
  for (std::size_t a = colon + 1; a <= text.size();) {
    const auto b = std::min(text.find(',', a), text.size());
    if (b > a) e.files.push_back(text.substr(a, b - a));
    a = b + 1;
  }
  if (e.files.empty()) throw std::invalid_argument("--exit '" + text + "': no files after D:");
  return e;
}

bool is_csv(const std::string& path) {
  return path.size() > 4 && path.compare(path.size() - 4, 4, ".csv") == 0;
}

}  // namespace

int cmd_fit_pile_exits(int argc, char** argv) {
  po::options_description opts("granflow fit pile-exits options");
  cg::ExitRegion region;
  cg::ReaderOptions ro;
  double speed = -1, from = 0, inflow = 0;
  PileFitOptions fit_options;
  opts.add_options()("help,h", "this help")(
      "exit", po::value<std::vector<std::string>>(),
      "D:FILE[,FILE...]: an exit width in m and its runs (granflow H5MD, LAMMPS dumps, or "
      "samples CSV from fit pile --samples-csv, told apart by the .csv ending); two or more")(
      "speed", po::value<double>(&speed), "arrival speed at the exit, m/s (required)")(
      "inflow", po::value<double>(&inflow), "Q_in, grains/s (required)")(
      "from", with_default(&from, 0), "skip frames before this time, s")(
      "bin-width", with_default(&fit_options.bin_width_m, fit_options.bin_width_m),
      "fit the laws to bin means of this width in h, m (0: to the frames)")(
      "dt", po::value<double>(&ro.dump_dt_s), "LAMMPS dumps: time step, s")(
      "tube",
      "samples CSV: taken over a tube's circular orifice of diameter D (3D; a trajectory says "
      "so itself)")("json", "machine-readable output");
  opts.add(exit_region_options(region));
  po::variables_map vm;
  if (!parse_command_line(argc, argv, opts, {}, vm, "granflow fit pile-exits")) return 2;
  if (vm.count("help") || !vm.count("exit") || !vm.count("speed") || !vm.count("inflow")) {
    std::cout << "usage: granflow fit pile-exits --speed V --inflow Q --exit D:FILE[,FILE...] "
                 "--exit D:FILE... [...]\n\n"
              << opts;
    return vm.count("help") ? 0 : 2;
  }
  if (!(speed >= 0) || !(inflow > 0)) {
    std::cerr << "granflow fit pile-exits: need --speed >= 0 m/s and --inflow > 0 grains/s\n";
    return 2;
  }
  // 2D, or 3D over a tube's orifice, from the data as `fit pile` takes it; one for all exits.
  ro.dimension = 0;
  region.tube = vm.count("tube") > 0;
  try {
    std::vector<PileCalibration> calibrations;
    int dimension = 0;
    for (const std::string& text : vm["exit"].as<std::vector<std::string>>()) {
      const ExitFiles e = parse_exit(text);
      cg::ExitRegion r = region;
      r.exit_width_m = e.exit_m;
      RegionGiven given = region_given(vm);
      given.exit_width = true;
      given.exit_option = "--exit";
      PileSampleSet set;
      for (const std::string& path : e.files)
        add_pile_samples(path, is_csv(path), r, given, ro, from, set);
      if (dimension != 0 && set.dimension() != dimension)
        throw std::invalid_argument("--exit '" + text + "' is " +
                                    (set.tube ? "over a tube's orifice" : "a slot of the plane") +
                                    " where the exits before it are not: one geometry for all");
      dimension = set.dimension();
      PileParameters start;
      start.dimension = dimension;
      calibrations.push_back(calibrate_pile(set.samples, e.exit_m, speed, start, fit_options));
    }
    const CriticalFromExits c = critical_exit_size_from_exits(calibrations, inflow);
    const ExitMaximum &a = c.exits[c.lower], &b = c.exits[c.lower + 1];
    if (vm.count("json")) {
      std::printf("{\n  \"arrival_m_s\": %.17g, \"inflow_per_s\": %.17g,\n  \"exits\": [\n", speed,
                  inflow);
      for (std::size_t k = 0; k < c.exits.size(); ++k)
        std::printf(
            "    {\"exit_width_m\": %.17g, \"q_max_per_s\": %.17g, \"q_max_sigma_per_s\": %.17g, "
            "\"h_at_max_m\": %.17g}%s\n",
            c.exits[k].exit_m, c.exits[k].q_max_per_s, c.exits[k].sigma_per_s,
            c.exits[k].h_at_max_m, k + 1 < c.exits.size() ? "," : "");
      std::printf(
          "  ],\n  \"critical_exit_m\": %.17g, \"critical_exit_sigma_m\": %.17g, \"alpha\": %.17g, "
          "\"between_m\": [%.17g, %.17g], \"extrapolated\": %s\n}\n",
          c.d_c_m, c.sigma_m, c.alpha, a.exit_m, b.exit_m, c.extrapolated ? "true" : "false");
      return 0;
    }
    std::printf("pile-height model calibrated at %zu exits (%s), arrival %g m/s:\n", c.exits.size(),
                dimension == 3 ? "a tube's circular orifices" : "slots of the plane", speed);
    for (const ExitMaximum& e : c.exits)
      std::printf("  D = %g mm: model Q_max = %.0f +- %.0f grains/s at h = %.1f mm\n",
                  e.exit_m * 1e3, e.q_max_per_s, e.sigma_per_s, e.h_at_max_m * 1e3);
    std::printf(
        "critical exit size d_c = %.2f +- %.2f mm for Q_in = %g grains/s: Q_max %s between D = "
        "%g and %g mm as D^%.2f (each calibration used at its own exit only)\n",
        c.d_c_m * 1e3, c.sigma_m * 1e3, inflow,
        c.extrapolated ? "EXTRAPOLATED from the exits" : "interpolated", a.exit_m * 1e3,
        b.exit_m * 1e3, c.alpha);
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "granflow fit pile-exits: " << e.what() << "\n";
    return 2;
  } catch (const cg::TrajectoryError& e) {
    std::cerr << "granflow fit pile-exits: " << e.what() << "\n";
    return 2;
  } catch (const TableError& e) {
    std::cerr << "granflow fit pile-exits: " << e.what() << "\n";
    return 2;
  } catch (const FitRefused& e) {
    std::cerr << "granflow fit pile-exits: refused: " << e.what() << "\n";
    return 4;
  }
}

}  // namespace granflow::app

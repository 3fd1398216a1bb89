// granflow fit beverloo|mankoc|hou TABLE.csv ...   and   granflow predict critical ...
#include <unistd.h>
#include <algorithm>
#include <boost/program_options.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "apps/app_util.hpp"
#include "apps/fit_legend.hpp"
#include "apps/subcommands.hpp"
#include "theory/beverloo.hpp"
#include "theory/hou_scaling.hpp"
#include "theory/pile_model.hpp"
#include "theory/table.hpp"

namespace po = boost::program_options;
using namespace granflow::theory;

namespace granflow::app {

namespace {

void print_fit(const FitResult& r, bool json, std::ostream& out) {
  if (json) {
    // Full precision: JSON is for scripts, which must get the numbers back bit for bit.
    const auto saved = out.precision(17);
    out << "{\"model\": \"" << r.model << "\", \"parameters\": {";
    for (std::size_t k = 0; k < r.values.size(); ++k)
      out << (k ? ", " : "") << "\"" << r.names[k] << "\": {\"value\": " << r.values[k]
          << ", \"error\": " << json_number(r.errors[k]) << "}";
    out << "}, \"correlation\": [";
    for (std::size_t a = 0; a < r.correlation.size(); ++a) {
      out << (a ? ", " : "") << "[";
      for (std::size_t b = 0; b < r.correlation.size(); ++b)
        out << (b ? ", " : "") << r.correlation[a][b];
      out << "]";
    }
    out << "], \"chi2\": " << r.chi2 << ", \"dof\": " << r.dof
        << ", \"chi2_per_dof\": " << r.chi2_per_dof
        << ", \"weighted\": " << (r.weighted ? "true" : "false") << ", \"aic\": " << r.aic
        << ", \"bic\": " << r.bic << ", \"loo_rms\": " << r.loo_rms << ", \"residuals\": [";
    for (std::size_t i = 0; i < r.residuals.size(); ++i) out << (i ? ", " : "") << r.residuals[i];
    out << "]}\n";
    out.precision(saved);
    return;
  }
  out << "model: " << r.model
      << (r.weighted ? " (weighted by the sigma column)"
                     : " (unweighted; errors scaled by sqrt(chi2/dof))")
      << "\n";
  for (std::size_t k = 0; k < r.values.size(); ++k) {
    char line[160];
    if (std::isfinite(r.errors[k]))
      std::snprintf(line, sizeof line, "  %-4s = %-14.8g +- %.3g\n", r.names[k].c_str(),
                    r.values[k], r.errors[k]);
    else
      std::snprintf(line, sizeof line, "  %-4s = %-14.8g (not determined by the data)\n",
                    r.names[k].c_str(), r.values[k]);
    out << line;
  }
  if (r.values.size() > 1) {
    out << "  correlation:";
    for (std::size_t a = 0; a < r.correlation.size(); ++a)
      for (std::size_t b = a + 1; b < r.correlation.size(); ++b)
        out << " " << r.names[a] << "-" << r.names[b] << " " << r.correlation[a][b];
    out << "\n";
  }
  char line[200];
  std::snprintf(line, sizeof line,
                "  chi2/dof = %.4g (dof %d)   AIC %.4g   BIC %.4g   leave-one-out rms %.4g\n",
                r.chi2_per_dof, r.dof, r.aic, r.bic, r.loo_rms);
  out << line << "  residuals:";
  for (double e : r.residuals) out << " " << e;
  out << "\n";
}

// How a plot shows the table's axes: labels with units, and the factor from the table's x
// units to the plotted ones (exits in m are drawn in mm).
struct PlotAxes {
  std::string x_label, y_label;
  double x_scale = 1;
};

// Data and the fits sampled over the data's range (no further), in plotted units, for
// plot_fit.py: the figure's data, kept beside it. Each fit is named by its legend.
void write_curves(const std::string& path, const std::vector<double>& x,
                  const std::vector<double>& y, const std::vector<double>& sigma,
                  const std::vector<std::pair<Model, FitResult>>& fits, const PlotAxes& axes) {
  std::ofstream o(path);
  o.precision(17);
  o << "kind,name,x,y,sigma\n";
  const std::string label = axes.x_label + "|" + axes.y_label;
  for (std::size_t i = 0; i < x.size(); ++i) {
    o << "data,\"" << label << "\"," << x[i] * axes.x_scale << "," << y[i] << ",";
    if (!sigma.empty()) o << sigma[i];
    o << "\n";
  }
  const double lo = *std::min_element(x.begin(), x.end()),
               hi = *std::max_element(x.begin(), x.end());
  for (const auto& [m, r] : fits)
    for (int i = 0; i <= 200; ++i) {
      const double xi = lo + (hi - lo) * i / 200.0;
      o << "fit,\"" << fit_legend(r) << "\"," << xi * axes.x_scale << "," << m.value(xi, r.values)
        << ",\n";
    }
  if (!o.flush()) throw std::runtime_error("cannot write '" + path + "'");
}

std::vector<double> optional_column(const Table& t, const std::string& name) {
  return t.has(name) ? t.column(name) : std::vector<double>{};
}

// Data and fits through plot_fit.py into `png`, with PNG.curves.csv (what it draws) beside it;
// 0 when written.
int plot_fits(const std::string& png, const std::vector<double>& x, const std::vector<double>& y,
              const std::vector<double>& sigma,
              const std::vector<std::pair<Model, FitResult>>& fits, const PlotAxes& axes) {
  const std::string curves = png + ".curves.csv";
  write_curves(curves, x, y, sigma, fits, axes);
  const int rc = run_script_beside_executable("plot_fit.py", "'" + curves + "' '" + png + "'");
  if (rc != 0) {
    std::cerr << "granflow fit: the plot was not written (plot_fit.py failed)\n";
    return 1;
  }
  return 0;
}

}  // namespace

int cmd_fit(int argc, char** argv) {
  // The pile calibration reads a trajectory, not a table: its own options (cmd_fit_pile.cpp).
  if (argc > 1 && std::string(argv[1]) == "pile") return cmd_fit_pile(argc - 1, argv + 1);
  if (argc > 1 && std::string(argv[1]) == "pile-exits")
    return cmd_fit_pile_exits(argc - 1, argv + 1);
  po::options_description opts("granflow fit options");
  std::string exit_col, rate_col, sigma_col, form;
  double grain = 0, number_density = 0, density = 0, g = 9.8;
  int dim = 2;
  opts.add_options()("help,h", "this help")(
      "model", po::value<std::string>(),
      "beverloo | mankoc | janda | hou (pile, pile-exits: see granflow fit pile --help)")(
      "table", po::value<std::string>(), "CSV table with a header row")(
      "dim", po::value<int>(&dim)->default_value(2), "2 (exponent 3/2) or 3 (exponent 5/2)")(
      "grain-diameter", with_default(&grain, 2e-3), "grain diameter d, m")(
      "number-density", po::value<double>(&number_density),
      "grains per m^2 (2D) or m^3 (3D) of the dense packing: fit a number rate")(
      "density", po::value<double>(&density),
      "bulk density, kg/m^2 (2D) or kg/m^3: fit a mass rate")(
      "gravity", with_default(&g, 9.8), "g, m/s^2 (paper: 9.8)")("free-exponent",
                                                                 "fit the Beverloo exponent too")(
      "exit-column", po::value<std::string>(&exit_col)->default_value("D_m"),
      "exit size column, m")("rate-column", po::value<std::string>(&rate_col)->default_value("Q"),
                             "rate column")(
      "sigma-column", po::value<std::string>(&sigma_col)->default_value("sigma_Q"),
      "standard errors of the rate (optional column)")(
      "form", po::value<std::string>(&form)->default_value("power"),
      "hou: power | power_offset | saturating | all, or your own expression in lambda, e.g. "
      "'a*lambda^b/(1+lambda/l0)' (+ - * / ^, exp log sqrt abs tanh pow)")(
      "start", po::value<std::string>(),
      "hou: start values by parameter name, e.g. a=100,b=1,l0=5 (a user form's others start at "
      "1)")("compare",
            "beverloo/mankoc/janda: fit all three and compare AIC, BIC and leave-one-out error")(
      "json", "machine-readable output")(
      "plot", po::value<std::string>(),
      "also write a PNG of the data and the fits (needs python3-matplotlib)");
  po::positional_options_description pos;
  pos.add("model", 1).add("table", 1);
  po::variables_map vm;
  if (!parse_command_line(argc, argv, opts, pos, vm, "granflow fit")) return 2;
  if (vm.count("help") || !vm.count("model") || !vm.count("table")) {
    std::cout
        << "usage: granflow fit beverloo|mankoc|hou TABLE.csv [options]\n"
        << "  beverloo/mankoc columns: D_m, Q [, sigma_Q];  hou columns: D_m, d_m, W_m, Qc\n\n"
        << opts;
    return vm.count("help") ? 0 : 2;
  }
  const std::string model = vm["model"].as<std::string>();
  const bool json = vm.count("json");
  try {
    const Table t = read_csv(vm["table"].as<std::string>());
    for (const auto& w : t.warnings) std::cerr << "granflow fit: warning: " << w << "\n";
    if (model == "hou") {
      std::vector<HouPoint> pts;
      const auto &e = t.column("D_m"), &d = t.column("d_m"), &w = t.column("W_m"),
                 &q = t.column("Qc");
      for (std::size_t i = 0; i < t.rows(); ++i)
        pts.push_back({e[i], d[i], w[i], q[i], t.lines[i]});
      const std::vector<std::string> forms =
          form == "all" ? hou_forms() : std::vector<std::string>{form};
      std::map<std::string, double> start;
      if (vm.count("start")) {
        std::stringstream ss(vm["start"].as<std::string>());
        std::string item;
        while (std::getline(ss, item, ',')) {
          const auto eq = item.find('=');
          char* end = nullptr;
          const double v = eq == std::string::npos ? NAN : std::strtod(item.c_str() + eq + 1, &end);
          if (eq == std::string::npos || eq == 0 || !end || *end || !std::isfinite(v)) {
            std::cerr << "granflow fit: --start item '" << item
                      << "' is not name=number (e.g. a=100,b=1)\n";
            return 2;
          }
          start[item.substr(0, eq)] = v;
        }
      }
      std::vector<std::pair<Model, FitResult>> fits;
      for (const auto& f : forms) {
        const CollapseResult r = fit_hou(f, pts, start);
        fits.emplace_back(hou_model(f), r.fit);
        print_fit(r.fit, json, std::cout);
        if (!json) {
          std::cout << "  collapse: rms relative residual " << r.rms_relative << " overall;";
          for (const auto& [k, v] : r.group_rms_relative) std::cout << " " << k << ": " << v << ";";
          std::cout << "\n";
        }
      }
      if (vm.count("plot")) {
        std::vector<double> lam, qc;
        for (const auto& p : pts) {
          lam.push_back(hou_lambda(p.exit_m, p.grain_m, p.width_m));
          qc.push_back(p.critical_rate);
        }
        return plot_fits(vm["plot"].as<std::string>(), lam, qc, {}, fits,
                         {"lambda = (D/d) D/(W - D) (1)", "critical inflow Q_c (grains/s)", 1});
      }
      return 0;
    }
    if (model != "beverloo" && model != "mankoc" && model != "janda") {
      std::cerr << "granflow fit: unknown model '" << model
                << "'; allowed: beverloo|mankoc|janda|hou|pile|pile-exits\n";
      return 2;
    }
    if ((number_density > 0) == (density > 0)) {
      std::cerr << "granflow fit: give exactly one of --number-density (grains per m^" << dim
                << ", > 0) or --density (kg per m^" << dim << ", > 0)\n";
      return 2;
    }
    if (dim != 2 && dim != 3) {
      std::cerr << "granflow fit: --dim " << dim << " out of range; allowed: 2 or 3\n";
      return 2;
    }
    if (!(grain > 0)) {
      std::cerr << "granflow fit: --grain-diameter " << grain << " must be > 0 m\n";
      return 2;
    }
    DischargeSetup s;
    s.dimension = dim;
    s.grain_diameter_m = grain;
    s.prefactor = (number_density > 0 ? number_density : density) * std::sqrt(g);
    s.free_exponent = vm.count("free-exponent");
    s.source_lines = t.lines;
    const auto& x = t.column(exit_col);
    const auto& y = t.column(rate_col);
    const auto sigma = optional_column(t, sigma_col);
    std::vector<std::pair<Model, FitResult>> fits;
    const bool compare = vm.count("compare");
    // With --compare a model the data cannot determine is reported and left out; alone, its
    // refusal is the answer (exit 4).
    auto add = [&](const std::string& name, Model m, auto fitter) {
      if (model != name && !compare) return;
      try {
        fits.emplace_back(std::move(m), fitter(s, x, y, sigma));
      } catch (const FitRefused& e) {
        if (!compare) throw;
        std::cout << (json ? "{\"model\": \"" + name + "\", \"refused\": \"" + e.what() + "\"}"
                           : "model: " + name + ": refused: " + e.what())
                  << "\n";
      }
    };
    add("beverloo", beverloo_model(s), fit_beverloo);
    add("mankoc", mankoc_model(s), fit_mankoc);
    add("janda", janda_model(s), fit_janda);
    for (const auto& [m, r] : fits) print_fit(r, json, std::cout);
    if (vm.count("plot")) {
      const PlotAxes axes{
          "exit size D (mm)",
          number_density > 0 ? "outflow rate Q (grains/s)" : "outflow rate Q (kg/s)", 1e3};
      const int rc = plot_fits(vm["plot"].as<std::string>(), x, y, sigma, fits, axes);
      if (rc != 0) return rc;
    }
    return 0;
  } catch (const TableError& e) {
    std::cerr << "granflow fit: bad table: " << e.what() << "\n";
    return 2;
  } catch (const FitRefused& e) {
    std::cerr << "granflow fit: refused: " << e.what() << "\n";
    return 4;
  }
}

int cmd_predict(int argc, char** argv) {
  po::options_description opts(
      "granflow predict critical options (pile-height model, theory/pile_model.hpp)");
  PileParameters p;
  double inflow = 3000, speed = 0, d_lo = 2.5e-3, d_hi = 0.059;
  opts.add_options()("help,h", "this help")("what", po::value<std::string>(), "critical")(
      "inflow", with_default(&inflow, 3000), "inflow Q_in, grains/s (paper: 3000)")(
      "speed", po::value<double>(&speed),
      "arrival speed at the exit, m/s (paper: sqrt(v0^2 + 2 g L))")(
      "n-sat", with_default(&p.n_sat_per_m2, p.n_sat_per_m2),
      "saturated exit number density, 1/m^2 (default: Hou's packing 0.65 for d = 2 mm)")(
      "h-n", with_default(&p.h_n_m, p.h_n_m), "density build-up height, m")(
      "a", with_default(&p.a, p.a), "fraction of the arrival speed at the exit")(
      "h-u", with_default(&p.h_u_m, p.h_u_m), "speed decay height, m")(
      "c", with_default(&p.c, p.c), "exit speed floor sqrt(c g D)")(
      "h-d", with_default(&p.h_d_m, p.h_d_m),
      "pile height over which collisions slow the floor, m (inf: no slowing)")(
      "b", with_default(&p.b, p.b), "deficit of the floor in a shallow pile (0: none)")(
      "h-r", with_default(&p.h_r_m, p.h_r_m), "pile height over which the floor builds up, m")(
      "s", with_default(&p.s, p.s), "fluctuation fraction of the arrival speed")(
      "h-s", with_default(&p.h_s_m, p.h_s_m), "fluctuation decay height, m")(
      "sigma-floor", with_default(&p.sigma_floor_m_s, p.sigma_floor_m_s),
      "velocity spread left in a deep pile, m/s")(
      "a-p", with_default(&p.a_p, p.a_p),
      "peak pile-driven exit speed, in units of sqrt(g D) (0: none)")(
      "h-p", with_default(&p.h_p_m, p.h_p_m), "pile height of the pile-driven speed's peak, m")(
      "d-min", with_default(&d_lo, d_lo), "search bracket, m")(
      "d-max", with_default(&d_hi, d_hi), "search bracket, m")("json", "JSON output");
  po::positional_options_description pos;
  pos.add("what", 1);
  po::variables_map vm;
  if (!parse_command_line(argc, argv, opts, pos, vm, "granflow predict")) return 2;
  if (vm.count("help")) {
    std::cout << "usage: granflow predict critical --inflow Q --speed V [model parameters]\n\n"
              << opts;
    return 0;
  }
  if (!vm.count("what") || vm["what"].as<std::string>() != "critical") {
    std::cerr << "granflow predict: say what to predict: 'critical' (granflow predict --help)\n";
    return 2;
  }
  if (!vm.count("speed")) {
    std::cerr << "granflow predict: --speed (the arrival speed at the exit, m/s; the paper's "
                 "sqrt(v0^2 + 2 g L)) is required\n";
    return 2;
  }
  if (!(inflow > 0) || !(speed >= 0) || !(d_lo > 0 && d_hi > d_lo)) {
    std::cerr << "granflow predict: need --inflow > 0, --speed >= 0 and 0 < --d-min < --d-max\n";
    return 2;
  }
  try {
    const double dc = critical_exit_size(p, inflow, speed, d_lo, d_hi);
    const FluxMaximum m = max_dilute_flux(p, dc, speed);
    if (vm.count("json")) {
      std::printf(
          "{\"inflow_per_s\": %.17g, \"arrival_speed_m_s\": %.17g, \"critical_exit_m\": %.17g, "
          "\"pile_height_at_max_m\": %.17g}\n",
          inflow, speed, dc, m.h_at_max_m);
    } else {
      std::printf(
          "critical exit size d_c = %.4f mm for Q_in = %.0f grains/s at arrival speed %.3g m/s\n"
          "(at d_c the dilute flux peaks at pile height %.2f mm; below d_c the flow turns dense)\n",
          dc * 1e3, inflow, speed, m.h_at_max_m * 1e3);
    }
    return 0;
  } catch (const std::domain_error& e) {
    std::cerr << "granflow predict: " << e.what() << "\n";
    return 4;
  }
}

}  // namespace granflow::app

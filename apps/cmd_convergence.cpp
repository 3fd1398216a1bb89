// granflow convergence: error against run time for the accuracy knobs.
//   granflow convergence collision [--speed V] [--wall] [--steps-per-contact a,b,..]
//                                  [--stiffness-scale a,b,..] [--csv FILE]
//     binary collisions through the engine, with velocity Verlet (lambda 1 and 0.5) and Gear's
//     predictor-corrector; errors of restitution and contact duration against
//     the independent ODE solution of the paper's (unsoftened) law, and of the energy for the
//     elastic law; cost as engine wall time per collision.
//   granflow convergence scene SCENE.ini --vary key=v1,v2,... [--vary ...] [--set k=v] [--csv F]
//     runs the scene once per value of each knob (the others at the scene's values); the FIRST
//     value of each ladder is its reference (list the most accurate first). Observables: steady
//     outflow rate (second half, with its block standard error) and the coarse-grained area
//     fraction above the exit (Gaussian w = 1 mm, exit column, 0-20 mm, second half).
#include <unistd.h>
#include <boost/program_options.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include "apps/app_util.hpp"
#include "apps/subcommands.hpp"
#include "coarsegrain/exit_sampler.hpp"
#include "coarsegrain/fields.hpp"
#include "dem/binary_collision.hpp"
#include "dem/channel.hpp"
#include "dem/collision_reference.hpp"
#include "dem/law_registry.hpp"
#include "dem/run_driver.hpp"
#include "dem/scene.hpp"

namespace po = boost::program_options;

namespace granflow::app {

namespace {

std::vector<double> numbers(const std::string& s, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end || !(v > 0))
      throw std::invalid_argument(what + ": '" + item + "' is not a positive number");
    out.push_back(v);
  }
  if (out.empty()) throw std::invalid_argument(what + ": empty list");
  return out;
}

int collision_ladder(const po::variables_map& vm, std::ostream& csv) {
  const bool wall = vm.count("wall");
  const auto steps = numbers(vm["steps-per-contact"].as<std::string>(), "--steps-per-contact");
  const auto scales = numbers(vm["stiffness-scale"].as<std::string>(), "--stiffness-scale");
  // The user's scene (its grains, law and softening), or the paper's when none is given.
  std::vector<std::string> sets;
  if (vm.count("set")) sets = vm["set"].as<std::vector<std::string>>();
  Scene paper = load_scene(vm.count("scene") ? vm["scene"].as<std::string>() : "", sets);
  if (paper.normal_law != "kuwabara_kono")
    throw SceneError(
        "convergence collision ladders the Kuwabara-Kono law (contact.normal_law = "
        "kuwabara_kono, whose softening it varies); the scene has '" +
        paper.normal_law + "'");
  paper.guard_enabled = false;  // only the impact speed is wanted from the set-up check
  // Default speed: the scene's largest expected impact speed (2.42 m/s for the paper's).
  const double v =
      vm["speed"].defaulted() ? check_time_step(paper).impact_speed_m_s : vm["speed"].as<double>();
  const double m = grain_spec(paper).mass(paper.min_radius());
  const double m_eff = wall ? m : 0.5 * m;
  // The scene's law, and the same scene softened f times more: the law registry and the scene's
  // own softening rule make both (physics.md 7), so the ladder cannot drift from what runs.
  auto softened = [&](double f) {
    std::vector<std::string> more = sets;
    char v[40];
    std::snprintf(v, sizeof v, "%.17g", paper.stiffness_scale * f);
    more.push_back(std::string("contact.stiffness_scale=") + v);
    return std::get<KuwabaraKonoNormal>(
        make_normal(load_scene(vm.count("scene") ? vm["scene"].as<std::string>() : "", more)));
  };
  const KuwabaraKonoNormal law = std::get<KuwabaraKonoNormal>(make_normal(paper));
  auto reference = [&](const KuwabaraKonoNormal& l) {
    return reference_collision([&](double x, double xd) { return l.force(x, xd); }, m_eff, v,
                               l.contact_time(m_eff, v));
  };
  const CollisionReference ref = reference(law);
  // Cost of simulating a fixed physical time, relative to the paper's law at 50 steps per contact:
  // the number of steps, dt_ref / dt (the wall time of one collision is the same for every
  // softening at fixed steps per contact; a softer contact needs fewer steps per second).
  const double dt_ref = law.contact_time(m_eff, v) / 50;
  csv << "knob,value,dt_s,dt_over_t_contact,wall_s,relative_cost,restitution,error_restitution,"
         "duration_s,error_duration,error_energy_elastic\n";
  std::printf(
      "binary %s collision at %.3g m/s, the scene's law: reference e = %.6f, t_c = %.4g s "
      "(GSL ODE)\n",
      wall ? "grain-wall" : "grain-grain", v, ref.restitution, ref.duration_s);
  std::printf("%-16s %9s %11s %10s %10s %12s %12s %12s\n", "knob", "value", "dt/t_c", "rel. cost",
              "e", "|e - e_ref|", "|t_c err|", "|dE| elastic");
  auto row = [&](const char* knob, double value, const KuwabaraKonoNormal& l, double per_contact,
                 double lambda = 1.0, Integrator integrator = Integrator::velocity_verlet) {
    CollisionSetup c;
    c.mass_kg = m;
    c.radius_m = paper.min_radius();
    c.speed_m_s = v;
    c.wall = wall;
    c.dt_s = l.contact_time(m_eff, v) / per_contact;
    c.velocity_prediction = lambda;
    c.integrator = integrator;
    const CollisionOutcome o = run_binary_collision(l, c);
    const CollisionReference own = reference(l);
    const CollisionOutcome el = run_binary_collision(HertzNormal{l.k_n}, c);
    const double e_err = std::abs(o.restitution - ref.restitution);
    // Softening changes the contact time by design (f^(2/5)): its error is against the softened
    // law's own ODE solution.
    const double t_err = std::abs(o.duration_s / own.duration_s - 1);
    const double en_err = std::abs(el.energy_ratio - 1);
    csv << knob << "," << value << "," << c.dt_s << "," << 1 / per_contact << "," << o.wall_s << ","
        << dt_ref / c.dt_s << "," << o.restitution << "," << e_err << "," << o.duration_s << ","
        << t_err << "," << en_err << "\n";
    std::printf("%-16s %9.4g %11.4g %10.3g %10.6f %12.3g %12.3g %12.3g\n", knob, value,
                1 / per_contact, dt_ref / c.dt_s, o.restitution, e_err, t_err, en_err);
  };
  for (double s : steps) row("steps_per_contact", s, law, s);
  // The integrator variant: damping sees the half-step velocity (lambda = 0.5, as LAMMPS).
  for (double s : steps) row("steps_lambda_0.5", s, law, s, 0.5);
  // The other integrator: Gear's 6-value predictor-corrector (one force evaluation per step,
  // like velocity Verlet, so the same steps cost the same).
  for (double s : steps) row("steps_gear5", s, law, s, 1.0, Integrator::gear5);
  for (double f : scales) {
    row("stiffness_scale", f, softened(f), 50);
  }
  return 0;
}

struct SceneRow {
  std::string knob, value, status = "complete";
  double wall_s = 0, q = 0, q_se = 0, nu_exit = 0, max_overlap = 0;
  double pile_m = 0;  // mean pile height over the exit, second half (coarsegrain/exit_sampler)
  long steps = 0;
};

SceneRow run_one(const std::string& file, std::vector<std::string> sets, const std::string& knob,
                 const std::string& value) {
  const std::string out = (std::filesystem::temp_directory_path() /
                           ("granflow_conv_" + std::to_string(::getpid()) + ".h5"))
                              .string();
  // The knob replaces the user's --set of the same key (a key may be set once), and the
  // output is this ladder's own scratch file.
  const auto sets_key = [](const std::string& key) {
    return [key](const std::string& set) { return set.rfind(key + "=", 0) == 0; };
  };
  std::erase_if(sets, sets_key(knob));
  std::erase_if(sets, sets_key("output.file"));
  sets.push_back(knob + "=" + value);
  sets.push_back("output.file=" + out);
  Scene s = load_scene(file, sets);
  RunOptions ro;
  ro.progress = false;
  const RunSummary r = run_scene(s, ro);
  if (r.stopped_by_guard) {
    std::filesystem::remove(out);
    SceneRow row{knob, value, "stopped by the guard: " + r.status};
    row.wall_s = r.wall_time_s;
    row.q = row.q_se = row.nu_exit = row.pile_m = std::numeric_limits<double>::quiet_NaN();
    row.max_overlap = r.max_overlap_over_radius;
    row.steps = static_cast<long>(r.steps);
    return row;
  }
  // Coarse-grained area fraction above the exit, second half of the run.
  cg::ReaderOptions rop;
  auto reader = cg::open_trajectory(out, rop);
  cg::Grid g;
  g.dim = s.dimension;
  const io::ChannelGeometry ch = channel_geometry(s);
  g.lo = {ch.exit_lo_x_m, ch.exit_plane_y_m, 0.0};
  g.hi = {ch.exit_hi_x_m, ch.exit_plane_y_m + 0.02, ch.depth_m};
  g.n = {std::max(1, static_cast<int>(s.exit_width_m / 1e-3)), 20, s.dimension == 3 ? 5 : 1};
  cg::CgOptions o;
  o.t_from = 0.5 * s.duration_s;
  const cg::CgResult c =
      cg::coarse_grain(*reader, g, cg::Kernel::make("gaussian", 1e-3, s.dimension), o);
  double nu = 0;
  for (double x : c.mean.volume_fraction) nu += x;
  nu /= static_cast<double>(c.mean.volume_fraction.size());
  // Pile height over the exit: the exit column's grains as a height at the dense packing, the
  // column reaching the top of the channel (2D scenes).
  double pile = std::numeric_limits<double>::quiet_NaN();
  if (s.dimension == 2) {
    cg::ExitRegion er = cg::exit_region(ch);
    er.column_height_m = s.height_m;
    reader->rewind();
    cg::Frame f;
    double sum = 0;
    int frames = 0;
    while (reader->next(f)) {
      if (f.time_s < o.t_from) continue;
      const auto smp = cg::sample_exit(f, er);
      if (!smp) continue;
      sum += smp->pile_height_m;
      ++frames;
    }
    if (frames > 0) pile = sum / frames;
  }
  std::filesystem::remove(out);
  SceneRow row{knob, value, "complete"};
  row.wall_s = r.wall_time_s;
  row.q = r.outflow_rate_per_s;
  row.q_se = r.outflow_rate_stderr_per_s;
  row.nu_exit = nu;
  row.pile_m = pile;
  row.max_overlap = r.max_overlap_over_radius;
  row.steps = static_cast<long>(r.steps);
  return row;
}

int scene_ladder(const po::variables_map& vm, std::ostream& csv) {
  if (!vm.count("scene")) throw std::invalid_argument("convergence scene: give the scene file");
  const std::string file = vm["scene"].as<std::string>();
  std::vector<std::string> sets;
  if (vm.count("set")) sets = vm["set"].as<std::vector<std::string>>();
  if (!vm.count("vary"))
    throw std::invalid_argument("convergence scene: give at least one --vary key=v1,v2,...");
  csv << "knob,value,wall_s,steps,outflow_per_s,outflow_stderr_per_s,error_outflow,area_fraction_"
         "exit,"
         "error_area_fraction,max_overlap_over_R,pile_height_m,error_pile_height_m\n";
  std::printf("%-26s %10s %9s %10s %9s %10s %8s %9s %8s %8s %8s\n", "knob", "value", "wall [s]",
              "Q [1/s]", "SE", "|Q-Q_ref|", "nu_exit", "|dnu|", "ov/R", "h [mm]", "|dh|");
  for (const auto& v : vm["vary"].as<std::vector<std::string>>()) {
    const auto eq = v.find('=');
    if (eq == std::string::npos)
      throw std::invalid_argument("--vary '" + v + "': expected key=v1,v2,...");
    const std::string key = v.substr(0, eq);
    std::vector<std::string> values;
    std::stringstream ss(v.substr(eq + 1));
    std::string item;
    while (std::getline(ss, item, ',')) values.push_back(item);
    SceneRow ref{};
    for (std::size_t k = 0; k < values.size(); ++k) {
      const SceneRow r = run_one(file, sets, key, values[k]);
      if (r.status != "complete") {
        std::printf("%-26s %10s %s\n", key.c_str(), values[k].c_str(), r.status.c_str());
        csv << key << "," << values[k] << "," << r.wall_s << "," << r.steps << ",,,,,,"
            << r.max_overlap << ",,\n";
        continue;
      }
      if (k == 0) ref = r;
      const double eq_ = std::abs(r.q - ref.q), enu = std::abs(r.nu_exit - ref.nu_exit),
                   eh = std::abs(r.pile_m - ref.pile_m);
      csv << key << "," << values[k] << "," << r.wall_s << "," << r.steps << "," << r.q << ","
          << r.q_se << "," << eq_ << "," << r.nu_exit << "," << enu << "," << r.max_overlap << ","
          << r.pile_m << "," << eh << "\n";
      std::printf("%-26s %10s %9.1f %10.1f %9.1f %10.1f %8.3f %9.3f %8.4f %8.2f %8.2f\n",
                  key.c_str(), values[k].c_str(), r.wall_s, r.q, r.q_se, eq_, r.nu_exit, enu,
                  r.max_overlap, r.pile_m * 1e3, eh * 1e3);
      std::fflush(stdout);
    }
  }
  return 0;
}

// Coarse-graining knobs on a trajectory: kernel width and averaging window. Observable: the area
// fraction field; error: rms difference from the ladder's first (reference) setting over the
// points where the reference exceeds 0.05, next to the rms standard error of the field itself
// (the statistical floor). Cost: wall time of the coarse-graining.
int cg_ladder(const po::variables_map& vm, std::ostream& csv) {
  if (!vm.count("scene")) throw std::invalid_argument("convergence cg: give the trajectory file");
  const std::string file = vm["scene"].as<std::string>();
  cg::ReaderOptions ro;
  if (vm.count("dt")) ro.dump_dt_s = vm["dt"].as<double>();
  auto reader = cg::open_trajectory(file, ro);
  const auto times = reader->frame_times();
  cg::Frame first;
  if (!reader->next(first)) throw cg::TrajectoryError("'" + file + "' has no frames");
  cg::Grid g;
  g.dim = first.dim;
  for (int a = 0; a < g.dim; ++a) {
    g.lo[a] = first.box_lo[a];
    g.hi[a] = first.box_hi[a];
    g.n[a] = std::max(1, static_cast<int>(std::lround((g.hi[a] - g.lo[a]) / 1e-3)));
  }
  const double t_end = times.back();
  const auto widths = numbers(vm["widths"].as<std::string>(), "--widths");
  const auto windows = numbers(vm["windows"].as<std::string>(), "--windows");
  csv << "knob,value,wall_s,frames,rms_error_area_fraction,rms_stderr_area_fraction\n";
  std::printf("%-10s %9s %9s %7s %14s %14s\n", "knob", "value", "wall [s]", "frames", "rms |dnu|",
              "rms SE(nu)");
  auto run = [&](double width, double window, cg::CgResult& out) {
    cg::CgOptions o;
    o.t_from = t_end - window;  // coarse_grain takes frames a rounding off the window's ends
    const auto t0 = std::chrono::steady_clock::now();
    out = cg::coarse_grain(*reader, g, cg::Kernel::make("gaussian", width, g.dim), o);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  auto ladder = [&](const char* knob, const std::vector<double>& values, bool is_width) {
    cg::CgResult ref;
    for (std::size_t k = 0; k < values.size(); ++k) {
      cg::CgResult r;
      const double wall = is_width ? run(values[k], windows[0], r) : run(widths[0], values[k], r);
      if (k == 0) ref = r;
      double e2 = 0, s2 = 0;
      std::size_t n = 0;
      for (std::size_t q = 0; q < r.mean.volume_fraction.size(); ++q) {
        if (!(ref.mean.volume_fraction[q] > 0.05)) continue;
        const double d = r.mean.volume_fraction[q] - ref.mean.volume_fraction[q];
        e2 += d * d;
        const double se = r.stderr_.volume_fraction[q];
        if (std::isfinite(se)) s2 += se * se;
        ++n;
      }
      const double rms = n ? std::sqrt(e2 / n) : 0, rse = n ? std::sqrt(s2 / n) : 0;
      csv << knob << "," << values[k] << "," << wall << "," << r.frames << "," << rms << "," << rse
          << "\n";
      std::printf("%-10s %9.4g %9.3f %7zu %14.4g %14.4g\n", knob, values[k], wall, r.frames, rms,
                  rse);
    }
  };
  ladder("width_m", widths, true);
  ladder("window_s", windows, false);
  return 0;
}

}  // namespace

int cmd_convergence(int argc, char** argv) {
  po::options_description opts("granflow convergence options");
  opts.add_options()("help,h", "this help")("mode", po::value<std::string>(), "collision | scene")(
      "scene", po::value<std::string>(),
      "scene file (scene mode; collision mode: its grains and law, default the paper's)")(
      "speed", with_default(nullptr, 2.42),
      "collision: impact speed, m/s (default: the scene's sqrt(v0^2 + 2 g L), 2.42 for the "
      "paper's)")("wall", "collision: grain against a wall instead of two grains")(
      "steps-per-contact", po::value<std::string>()->default_value("200,100,50,20,10,5"),
      "collision: time steps per contact duration")(
      "stiffness-scale", po::value<std::string>()->default_value("1,10,100,1000"),
      "collision: softening f at 50 steps per contact")(
      "vary", po::value<std::vector<std::string>>()->composing(),
      "scene: key=v1,v2,... (most accurate first)")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "scene and collision: fixed overrides key=value")(
      "widths", po::value<std::string>()->default_value("0.0005,0.001,0.002,0.004"),
      "cg: Gaussian widths, m (first = reference)")(
      "windows", po::value<std::string>()->default_value("0.5,0.2,0.1,0.05"),
      "cg: averaging windows ending at the last frame, s (first = reference)")(
      "dt", po::value<double>(), "cg: LAMMPS dump time step, s")("csv", po::value<std::string>(),
                                                                 "also write the table as CSV");
  po::positional_options_description pos;
  pos.add("mode", 1).add("scene", 1);
  po::variables_map vm;
  if (!parse_command_line(argc, argv, opts, pos, vm, "granflow convergence")) return 2;
  if (vm.count("help") || !vm.count("mode")) {
    std::cout << "usage: granflow convergence collision [SCENE.ini] [--set key=value ...] "
                 "[options]\n"
                 "       granflow convergence scene SCENE.ini --vary key=v1,v2,... [options]\n"
                 "       granflow convergence cg TRAJECTORY [--widths ...] [--windows ...]\n\n"
              << opts;
    return vm.count("help") ? 0 : 2;
  }
  std::ostringstream table;
  table.precision(12);
  try {
    const std::string mode = vm["mode"].as<std::string>();
    int rc;
    if (mode == "collision") {
      rc = collision_ladder(vm, table);
    } else if (mode == "scene") {
      rc = scene_ladder(vm, table);
    } else if (mode == "cg") {
      rc = cg_ladder(vm, table);
    } else {
      std::cerr << "granflow convergence: unknown mode '" << mode
                << "'; allowed: collision|scene|cg\n";
      return 2;
    }
    if (vm.count("csv")) std::ofstream(vm["csv"].as<std::string>()) << table.str();
    return rc;
  } catch (const SceneError& e) {
    std::cerr << "granflow convergence: bad scene: " << e.what() << "\n";
    return 2;
  } catch (const cg::TrajectoryError& e) {
    std::cerr << "granflow convergence: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {  // a malformed option value
    std::cerr << "granflow convergence: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "granflow convergence: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace granflow::app

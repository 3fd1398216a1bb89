// granflow study STUDY.ini -o DIR [--jobs N] [--reanalyse]
//   The paper's study from one file: the critical exit size by bisection for each speed beside
//   the pile-height model (Fig. 3), optionally a discharge sweep over more exits, the outflow
//   against exit size from all these runs (Fig. 4), and a summary page. Each step is the command it
//   prints (granflow sweep, granflow critical), run in this process, so a stopped study started
//   again continues every step where it stopped.
#include <boost/program_options.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <utility>

#include "apps/app_util.hpp"
#include "apps/subcommands.hpp"
#include "apps/sweep_runner.hpp"
#include "dem/scene.hpp"
#include "dem/scene_geometry.hpp"
#include "dem/scene_resolve.hpp"
#include "io/output_file.hpp"
#include "study/sweep_plan.hpp"
#include "study/sweep_record.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace granflow::app {

namespace {

// The study file's keys, each with what it means; one table for the parser and for --help.
struct StudyFile {
  std::string scene, speeds, exits, bracket, tolerance, maps_exit, maps_from, maps_width,
      maps_spacing, dense_pile_height, extend_undecided, growth_tolerance, drift;
  std::vector<std::string> sets;
  int seeds = 1;
};

po::options_description study_keys(StudyFile& f) {
  po::options_description d("study file keys");
  d.add_options()("study.scene", po::value<std::string>(&f.scene)->required(),
                  "the scene, relative to the study file")(
      "study.set", po::value<std::vector<std::string>>(&f.sets)->composing(),
      "a scene override for every run (repeat the line): section.key=value")(
      "study.speeds", po::value<std::string>(&f.speeds)->required(),
      "insertion speeds v0, m/s: 0,2,4 (the paper's)")(
      "study.seeds", po::value<int>(&f.seeds)->default_value(1), "runs per point")(
      "discharge.exits", po::value<std::string>(&f.exits),
      "exit widths of a discharge sweep beside the searches' own runs, m: FIRST:STEP:LAST or a "
      "list (omitted: Fig. 4 shows the searches' runs only)")(
      "critical.bracket", po::value<std::string>(&f.bracket)->required(),
      "dense and dilute ends of the d_c search, m: A,B")(
      "critical.tolerance", po::value<std::string>(&f.tolerance)->required(),
      "width of the final bracket, m")(
      "critical.dense_pile_height", po::value<std::string>(&f.dense_pile_height),
      "the classifier's dense pile height for every run, m (--dense-pile-height; omitted: its "
      "default, for the paper's 300 mm channel)")(
      "critical.growth_tolerance", po::value<std::string>(&f.growth_tolerance),
      "the classifier's growth tolerance T for every run, a fraction of the inflow "
      "(--growth-tolerance; omitted: its default)")(
      "critical.drift", po::value<std::string>(&f.drift),
      "the classifier's steady-pile drift D for every run, a fraction of the inflow (--drift; "
      "omitted: its default)")(
      "critical.extend_undecided", po::value<std::string>(&f.extend_undecided),
      "run an undecided point again, longer, up to this many simulated seconds "
      "(--extend-undecided; omitted: 0, report it undecided)")(
      "maps.exit", po::value<std::string>(&f.maps_exit),
      "exit width of the density and speed maps (the paper's Figs. 5-6: 0.018), m; omitted: no "
      "maps")("maps.from", po::value<std::string>(&f.maps_from)->default_value("0"),
              "the maps average the frames from this time on, s")(
      "maps.width", po::value<std::string>(&f.maps_width),
      "the maps' kernel width, m (granflow cg --width; omitted: its default, 1 mm, for the "
      "paper's 2 mm grains)")("maps.spacing", po::value<std::string>(&f.maps_spacing),
                              "the maps' grid spacing, m (granflow cg --spacing; omitted: 1 mm)");
  return d;
}

// Runs `granflow ARGS` in this process, after printing it.
int step(const std::vector<std::string>& args, int (*command)(int, char**)) {
  std::string line = "granflow";
  for (const auto& a : args) line += " " + (a.find(' ') == std::string::npos ? a : "'" + a + "'");
  std::fflush(stdout);  // the previous step's report before this line
  std::fprintf(stderr, "granflow study: %s\n", line.c_str());
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  return command(static_cast<int>(copy.size()), argv.data());
}

}  // namespace

int cmd_study(int argc, char** argv) {
  StudyFile f;
  std::string jobs = "0";
  po::options_description opts("granflow study options");
  opts.add_options()("help,h", "this text, with the study file's keys")(
      "study", po::value<std::string>(), "the study file (INI), e.g. data/studies/huang2006.ini")(
      "output,o", po::value<std::string>(), "the study's directory (made if missing)")(
      "jobs,j", po::value<std::string>(&jobs)->default_value("0"),
      "runs side by side, one thread each (0: the cores available)")(
      "seeds", po::value<int>(),
      "runs per point, instead of the study file's study.seeds (the same directory reuses "
      "the runs of fewer seeds: seed 1 is the same run)")(
      "no-figures",
      "leave out the figures and the summary (no matplotlib needed; without this option a "
      "study whose plotting scripts or matplotlib are missing is refused before it runs)")(
      "reanalyse",
      "classify the finished runs of every step again by the study's rule (granflow sweep "
      "--reanalyse): after a change of the classifier, nothing runs again for it");
  po::positional_options_description pos;
  pos.add("study", 1);
  po::variables_map vm;
  if (!parse_command_line(argc, argv, opts, pos, vm, "granflow study")) return 2;
  if (vm.count("help") || !vm.count("study") || !vm.count("output")) {
    std::cout << "usage: granflow study STUDY.ini -o DIR [--jobs N]\n\n"
                 "Runs, in DIR: discharge/ (granflow sweep over the exits and speeds, when the "
                 "study names exits), critical/ (granflow critical for each speed: d_c by "
                 "bisection beside the pile-height model), fig_pile_vV.png for each speed V "
                 "(granflow fit pile on the run at the search's dense end: outflow against pile "
                 "height), maps/ (when the study names a maps exit: one run per speed and its "
                 "fields), then the figures fig4_outflow_against_exit.png, "
                 "fig3_dc_against_arrival.png, fig5_density_maps.png, fig6_speed_maps.png and "
                 "summary.md (scripts/plot_study.py, matplotlib). Started again, every step "
                 "reuses the runs it finished.\n\n"
              << opts << "\n"
              << study_keys(f);
    return vm.count("help") ? 0 : 2;
  }
  const std::string path = vm["study"].as<std::string>();
  const std::string dir = vm["output"].as<std::string>();
  try {
    std::ifstream in(path);
    if (!in) throw po::error("cannot read the study file '" + path + "'");
    po::variables_map sv;
    po::store(po::parse_config_file(in, study_keys(f), false), sv);
    po::notify(sv);
  } catch (const po::error& e) {
    std::cerr << "granflow study: " << path << ": " << e.what() << "\n";
    return 2;
  }
  if (vm.count("seeds")) f.seeds = vm["seeds"].as<int>();
  if (f.seeds < 1) {
    std::cerr << "granflow study: seeds " << f.seeds << ": allowed 1 or more\n";
    return 2;
  }
  const fs::path scene = fs::path(path).parent_path() / f.scene;
  std::vector<std::string> common{scene.string()};
  for (const auto& s : f.sets) common.insert(common.end(), {"--set", s});
  common.insert(common.end(), {"--seeds", std::to_string(f.seeds), "--jobs", jobs});
  // The classifier's settings: every sweep of the study classifies its runs alike.
  for (const auto& [option, value] : {std::pair{"--dense-pile-height", &f.dense_pile_height},
                                      {"--growth-tolerance", &f.growth_tolerance},
                                      {"--drift", &f.drift},
                                      {"--extend-undecided", &f.extend_undecided}})
    if (!value->empty()) common.insert(common.end(), {option, *value});
  if (vm.count("reanalyse")) common.push_back("--reanalyse");
  // The figures come last, after up to an hour of runs: what would stop them is said now.
  const bool figures = vm.count("no-figures") == 0;
  if (figures) {
    if (const std::string why = plotting_unavailable({"plot_study.py", "plot_pile.py"});
        !why.empty()) {
      std::cerr << "granflow study: the figures could not be made (" << why
                << "); nothing was run. Run the granflow of a build tree (the build copies the "
                   "scripts beside it) with matplotlib installed (scripts/install-deps.sh), or "
                   "pass --no-figures for the runs and tables alone\n";
      return 2;
    }
  }
  const auto start = std::chrono::steady_clock::now();
  Scene base;
  try {
    base = load_scene(scene.string(), f.sets);
  } catch (const std::exception& e) {
    std::cerr << "granflow study: " << path << ": " << e.what() << "\n";
    return 2;
  }

  if (!f.exits.empty()) {
    std::vector<std::string> sweep{"sweep"};
    sweep.insert(sweep.end(), common.begin(), common.end());
    sweep.insert(sweep.end(), {"--vary", "inflow.speed_m_s=" + f.speeds, "--vary",
                               "channel.exit_width_m=" + f.exits, "--keep", "observables", "-o",
                               (fs::path(dir) / "discharge").string()});
    if (const int rc = step(sweep, cmd_sweep); rc != 0) return rc;
  }

  std::vector<std::string> critical{"critical"};
  critical.insert(critical.end(), common.begin(), common.end());
  critical.insert(critical.end(),
                  {"--speed", f.speeds, "--bracket", f.bracket, "--tolerance", f.tolerance,
                   "--keep", "all", "-o", (fs::path(dir) / "critical").string()});
  if (const int rc = step(critical, cmd_critical); rc != 0) return rc;

  // The paper's explanation (Sec. 4): outflow against the pile's height, measured in the run at
  // each search's final dense end (the run the model is calibrated on), with the fitted laws.
  {
    const fs::path crit = fs::path(dir) / "critical";
    std::map<std::string, std::pair<double, std::string>> dense_end;  // speed -> (exit, file)
    for (const auto& entry : fs::directory_iterator(crit / "runs")) {
      if (entry.path().extension() != ".row") continue;
      const study::PointRecord r = study::read_record(entry.path().string());
      if (r.state != "dense" || r.trajectory.empty() || r.seed != base.seed) continue;
      std::string speed;
      double exit = -1;
      for (const auto& [k, v] : r.varied) {
        if (k == "inflow.speed_m_s") speed = v;
        if (k == "channel.exit_width_m") exit = std::stod(v);
      }
      auto& best = dense_end[speed];
      if (!speed.empty() && exit > best.first) best = {exit, r.trajectory};
    }
    for (const auto& [speed, end] : dense_end) {
      // Without figures, the samples the figure would draw.
      const fs::path made = fs::path(dir) / (figures ? "fig_pile_v" + speed + ".png"
                                                     : "pile_v" + speed + "_samples.csv");
      if (fs::exists(made) || end.second.empty()) continue;
      Scene at = base;
      at.inflow_speed_m_s = std::stod(speed);
      if (const int rc = step({"fit", "pile", (crit / "runs" / end.second).string(), "--speed",
                               std::to_string(arrival_speed_m_s(at)),
                               figures ? "--plot" : "--samples-csv", made.string()},
                              cmd_fit);
          rc != 0)
        return rc;
    }
  }

  if (!f.maps_exit.empty()) {
    // One run per speed at the maps' exit, with its frames, then its fields. A run of the
    // search at that exit is the same run (the same resolved scene, so the same key, and its
    // frames kept): it is used as it is, and only the speeds without one are run.
    const fs::path maps = fs::path(dir) / "maps";
    std::map<std::string, fs::path> trajectory;  // speed -> the run's file
    std::vector<std::string> speeds;
    {
      std::stringstream list(f.speeds);
      for (std::string v; std::getline(list, v, ',');) speeds.push_back(v);
    }
    std::map<std::string, std::string> key_of;  // scene key -> speed
    for (const std::string& v : speeds) {
      study::SweepPoint p;
      p.varied = {{"inflow.speed_m_s", v}, {"channel.exit_width_m", f.maps_exit}};
      p.seed = base.seed;
      key_of[sweep_point_key(scene.string(), f.sets, p)] = v;
    }
    auto take_runs = [&](const fs::path& runs_dir) {
      if (!fs::is_directory(runs_dir)) return;
      for (const auto& entry : fs::directory_iterator(runs_dir)) {
        if (entry.path().extension() != ".row") continue;
        const study::PointRecord r = study::read_record(entry.path().string());
        const auto it = key_of.find(r.scene_key);
        if (it == key_of.end() || r.seed != base.seed || r.trajectory.empty()) continue;
        trajectory.emplace(it->second, runs_dir / r.trajectory);
      }
    };
    take_runs(fs::path(dir) / "critical" / "runs");
    std::string missing;
    for (const std::string& v : speeds)
      if (!trajectory.count(v)) missing += (missing.empty() ? "" : ",") + v;
    if (!missing.empty()) {
      std::vector<std::string> runs{"sweep"};
      runs.insert(runs.end(), common.begin(), common.end());
      runs.insert(runs.end(),
                  {"--vary", "inflow.speed_m_s=" + missing, "--vary",
                   "channel.exit_width_m=" + f.maps_exit, "--keep", "all", "-o", maps.string()});
      if (const int rc = step(runs, cmd_sweep); rc != 0) return rc;
      take_runs(maps / "runs");
    }
    fs::create_directories(maps);
    for (const auto& [speed, run] : trajectory) {
      const std::string fields = (maps / ("fields_v" + speed + ".h5")).string();
      if (fs::exists(fields)) continue;  // made by an earlier invocation
      const std::string name = run.string();
      std::vector<std::string> cg{"cg", name, "--from", f.maps_from, "-o", fields};
      if (!f.maps_width.empty()) cg.insert(cg.end(), {"--width", f.maps_width});
      if (!f.maps_spacing.empty()) cg.insert(cg.end(), {"--spacing", f.maps_spacing});
      if (const int rc = step(cg, cmd_cg); rc != 0) return rc;
    }
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fprintf(stderr, "granflow study: runs done in %.0f s of wall time\n", wall);
  if (!figures) return 0;
  std::string command = "granflow study";
  for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  // The experiment weighed its outflow (g/s): a tube's study tables it so, at the mean grain's
  // mass (a tube's beads are monodisperse unless the scene says otherwise).
  std::string grain_mass;
  if (base.channel_shape == "tube") {
    char m[40];
    std::snprintf(m, sizeof m, "%.17g", grain_spec(base).mass(base.radius_m));
    grain_mass = std::string(" --grain-mass-kg ") + m;
    // The tube is fed from rest at its top (the funnel): each speed is a tube length.
    std::snprintf(m, sizeof m, "%.17g", base.g_m_s2);
    grain_mass += std::string(" --tube-length-g ") + m;
  }
  const int rc = run_script_beside_executable(
      "plot_study.py", "'" + dir + "' --wall-s " + std::to_string(wall) + " --command '" + command +
                           "' --study '" + path + "'" +
                           (f.maps_exit.empty() ? "" : " --maps-exit " + f.maps_exit) + grain_mass);
  if (rc != 0) {
    std::cerr << "granflow study: the figures were not made (plot_study.py failed; matplotlib "
                 "installed? scripts/install-deps.sh installs it)\n";
    return 1;
  }
  return 0;
}

}  // namespace granflow::app

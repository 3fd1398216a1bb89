// granflow study STUDY.ini -o DIR [--jobs N]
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

#include "apps/app_util.hpp"
#include "apps/subcommands.hpp"
#include "io/output_file.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace granflow::app {

namespace {

// The study file's keys, each with what it means; one table for the parser and for --help.
struct StudyFile {
  std::string scene, speeds, exits, bracket, tolerance;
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
      "width of the final bracket, m");
  return d;
}

// Runs `granflow ARGS` in this process, after printing it.
int step(const std::vector<std::string>& args, int (*command)(int, char**)) {
  std::string line = "granflow";
  for (const auto& a : args) line += " " + (a.find(' ') == std::string::npos ? a : "'" + a + "'");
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
      "no-figures", "leave out the figures and the summary (no matplotlib needed)");
  po::positional_options_description pos;
  pos.add("study", 1);
  po::variables_map vm;
  if (!parse_command_line(argc, argv, opts, pos, vm, "granflow study")) return 2;
  if (vm.count("help") || !vm.count("study") || !vm.count("output")) {
    std::cout << "usage: granflow study STUDY.ini -o DIR [--jobs N]\n\n"
                 "Runs, in DIR: discharge/ (granflow sweep over the exits and speeds, when the "
                 "study names exits), critical/ (granflow critical for each speed: d_c by "
                 "bisection beside the pile-height model), then "
                 "the figures fig4_outflow_against_exit.png and fig3_dc_against_arrival.png and "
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
  const fs::path scene = fs::path(path).parent_path() / f.scene;
  std::vector<std::string> common{scene.string()};
  for (const auto& s : f.sets) common.insert(common.end(), {"--set", s});
  common.insert(common.end(), {"--seeds", std::to_string(f.seeds), "--jobs", jobs});
  const auto start = std::chrono::steady_clock::now();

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

  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fprintf(stderr, "granflow study: runs done in %.0f s of wall time\n", wall);
  if (vm.count("no-figures")) return 0;
  std::string command = "granflow study";
  for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  const int rc = run_script_beside_executable(
      "plot_study.py", "'" + dir + "' --wall-s " + std::to_string(wall) + " --command '" + command +
                           "' --study '" + path + "'");
  if (rc != 0) {
    std::cerr << "granflow study: the figures were not made (plot_study.py failed; matplotlib "
                 "installed? scripts/install-deps.sh installs it)\n";
    return 1;
  }
  return 0;
}

}  // namespace granflow::app

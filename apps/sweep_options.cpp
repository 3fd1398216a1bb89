#include "apps/sweep_options.hpp"

#include <set>

#include "apps/app_util.hpp"
#include "apps/mpi_runs.hpp"
#include "io/adaptive_team.hpp"

namespace po = boost::program_options;

namespace granflow::app {

po::options_description sweep_options(SweepArguments& a, const char* keep_default) {
  a.keep = keep_default;
  po::options_description o("runs and their states");
  o.add_options()("set", po::value<std::vector<std::string>>()->composing(),
                  "override a scene key for every run: --set section.key=value")(
      "seeds", po::value<int>(&a.seeds)->default_value(1),
      "runs per point, with run.seed = the scene's seed, +1, ...")(
      "jobs,j", po::value<int>(&a.jobs)->default_value(0),
      "runs side by side, one thread each; 0: the cores this process may use. Never more "
      "than the free cores: a run that shares its core with another goes 5-10x slower. Under "
      "mpirun (mpirun -np N granflow sweep ...): runs per rank, 0 meaning 1; start one rank "
      "per core, or ranks x jobs = the cores of each node where ranks are fewer")(
      "keep", po::value<std::string>(&a.keep)->default_value(keep_default),
      "what each run leaves in DIR/runs: all (the trajectory), observables (the file without "
      "its frames; what the classifier reads), none (the table's row and the log only)")(
      "extend-undecided", with_default(&a.extend_to_s, 0.0),
      "run an undecided point again with twice its run.duration_s, up to this many simulated "
      "seconds, continuing it from its end (granflow run --continue; 0: report it undecided)")(
      "growth-tolerance",
      with_default(&a.rule.growth_tolerance_fraction, a.rule.growth_tolerance_fraction),
      "T as a fraction of the inflow rate (see the rule below)")(
      "drift", with_default(&a.rule.drift_fraction, a.rule.drift_fraction),
      "D as a fraction of the inflow rate: a growth below it is a steady pile's drift (see "
      "the rule below)")("z", with_default(&a.rule.z, a.rule.z),
                         "standard errors a state must clear")(
      "window-start", with_default(&a.rule.window_start_fraction, a.rule.window_start_fraction),
      "the window starts at this fraction of the run")(
      "dense-pile-height", with_default(&a.rule.dense_pile_height_m, a.rule.dense_pile_height_m),
      "with inflow.fixed_n reached: dense when the pile above the exit is this high, m")(
      "reanalyse",
      "classify every finished point again from its file, by the rule given now (nothing runs "
      "again): a point whose state or reason changes says so and its row is rewritten; a file "
      "without its frames (--keep observables) keeps the pile height its row holds")(
      "output,o", po::value<std::string>(),
      "the directory of the runs and tables (made if missing)")(
      "quiet,q", "no progress line and no line per finished run")(
      "verbose", "also print HDF5's own error stack when a write fails");
  return o;
}

std::string sweep_settings(const po::variables_map& vm, const SweepArguments& a,
                           const std::vector<std::string>& varied_keys, SweepSettings& s) {
  try {
    study::check_rule(a.rule);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  if (!vm.count("output")) return "-o DIR is required (the directory of the runs and tables)";
  if (a.keep != "all" && a.keep != "observables" && a.keep != "none")
    return "--keep '" + a.keep + "': allowed all, observables, none";
  const int cores = affinity_cores();
  const int jobs = a.jobs == 0 ? (mpi_ranks() > 1 ? 1 : cores) : a.jobs;
  if (jobs < 1 || jobs > 1024)
    return "--jobs " + std::to_string(a.jobs) + ": allowed 1 to 1024 (0: the " +
           std::to_string(cores) + " cores available)";
  if (!(a.extend_to_s >= 0)) return "--extend-undecided: allowed >= 0 s";
  s.scene_path = vm.count("scene") ? vm["scene"].as<std::string>() : "";
  if (vm.count("set")) s.sets = vm["set"].as<std::vector<std::string>>();
  s.dir = vm["output"].as<std::string>();
  s.jobs = jobs;
  s.keep = a.keep == "all" ? Keep::all : a.keep == "none" ? Keep::none : Keep::observables;
  s.rule = a.rule;
  s.extend_undecided_to_s = a.extend_to_s;
  s.quiet = vm.count("quiet") > 0;
  s.reanalyse = vm.count("reanalyse") > 0;
  s.table.scene = s.scene_path;
  s.table.rule = a.rule;
  const std::set<std::string> varied(varied_keys.begin(), varied_keys.end());
  for (const auto& set : s.sets) {
    const std::string key = set.substr(0, set.find('='));
    if (varied.count(key)) return "--set " + set + ": '" + key + "' is also varied; give it once";
    if (key == "output.file" || key == "run.threads")
      return "--set " + set + ": the sweep sets '" + key +
             "' itself (DIR/runs/NAME.h5, one thread per run)";
    if (key == "run.seed" && a.seeds > 1)
      return "--set " + set + " with --seeds " + std::to_string(a.seeds) +
             ": the seeds start at the scene's run.seed; set it in the scene";
  }
  for (const char* k : {"output.file", "run.threads", "run.seed"})
    if (varied.count(k))
      return std::string("'") + k + "' cannot be varied: " +
             (std::string(k) == "run.seed" ? "use --seeds N" : "the sweep sets it itself");
  return "";
}

std::string sweep_help_tail(const study::ClassifierRule& rule) {
  return "\nThe state of each run (study/classifier.hpp):\n  " + study::describe_rule(rule) +
         "\n\nExit status: 0 every run finished; 1 some runs failed (their logs are named; the "
         "same command retries them); 2 bad input; 5 output failed; 130/143 stopped by "
         "SIGINT/SIGTERM (the same command continues).\n";
}

}  // namespace granflow::app

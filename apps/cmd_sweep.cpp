// granflow sweep SCENE.ini --vary KEY=FIRST:STEP:LAST|V1,V2,... [--vary ...] [--seeds N]
//   [--jobs N] [--keep all|observables|none] [--set KEY=VALUE ...] -o DIR
#include <boost/program_options.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <set>

#include "apps/app_util.hpp"
#include "apps/child_process.hpp"
#include "apps/stop_signals.hpp"
#include "apps/subcommands.hpp"
#include "apps/sweep_options.hpp"
#include "apps/sweep_runner.hpp"
#include "dem/scene.hpp"
#include "io/hdf5_errors.hpp"
#include "io/output_file.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace granflow::app {

int cmd_sweep(int argc, char** argv) {
  SweepArguments args;
  po::options_description opts("granflow sweep options");
  opts.add_options()("help,h", "this text, with the state classifier's rule")(
      "scene", po::value<std::string>(), "scene file (INI); omitted: the defaults")(
      "vary", po::value<std::vector<std::string>>()->composing(),
      "a key and its values: section.key=FIRST:STEP:LAST (LAST included) or "
      "section.key=V1,V2,...; repeatable, the first outermost");
  opts.add(sweep_options(args, "observables"));
  po::positional_options_description pos;
  pos.add("scene", 1);
  po::variables_map vm;
  if (!parse_command_line(argc, argv, opts, pos, vm, "granflow sweep")) return 2;
  if (vm.count("help")) {
    std::cout << "usage: granflow sweep [SCENE.ini] --vary section.key=VALUES [--vary ...] "
                 "[--seeds N] [--jobs N] -o DIR\n\n"
                 "Runs every point of the Cartesian product of the --vary values (times the "
                 "seeds), side by side, one thread each, and writes DIR/sweep.csv and "
                 "DIR/sweep.h5, a row per run. Started again with the same command it skips "
                 "the points already finished (keyed by the resolved scene) and continues "
                 "stopped ones from their checkpoints. Ctrl-C or SIGTERM stops every running "
                 "point with a checkpoint.\n\n"
              << opts << sweep_help_tail(args.rule);
    return 0;
  }
  io::set_hdf5_diagnostics(vm.count("verbose") > 0);
  if (!vm.count("vary")) {
    std::cerr << "granflow sweep: give at least one --vary section.key=VALUES\n";
    return 2;
  }
  SweepSettings s;
  for (int i = 0; i < argc; ++i)
    s.table.command += (i ? " " : "granflow sweep") + std::string(i ? argv[i] : "");
  std::vector<study::SweepPoint> points;
  try {
    std::vector<study::Variation> vary;
    for (const auto& v : vm["vary"].as<std::vector<std::string>>())
      vary.push_back(study::parse_variation(v));
    for (const auto& v : vary) s.table.varied_keys.push_back(v.key);
    const std::string bad = sweep_settings(vm, args, s.table.varied_keys, s);
    if (!bad.empty()) throw SceneError(bad);
    const Scene base = load_scene(s.scene_path, s.sets);
    points = study::plan_sweep(vary, base.seed, args.seeds);
    SweepRunner check(s, nullptr);
    check.check(points);
    if (fs::exists(s.dir) && !fs::is_directory(s.dir))
      throw io::OutputPathError("-o '" + s.dir + "' exists and is not a directory");
    fs::create_directories(s.dir);
    io::check_output_path((fs::path(s.dir) / "sweep.csv").string(), {s.scene_path}, "-o");
    io::check_output_path((fs::path(s.dir) / "sweep.h5").string(), {s.scene_path}, "-o");
  } catch (const SceneError& e) {
    std::cerr << "granflow sweep: " << e.what() << "\n";
    return 2;
  } catch (const io::OutputPathError& e) {
    std::cerr << "granflow sweep: " << e.what() << "\n";
    return 2;
  } catch (const fs::filesystem_error& e) {
    std::cerr << "granflow sweep: -o '" << s.dir << "': " << e.code().message() << "\n";
    return 2;
  }
  SweepOutcome out;
  try {
    SweepRunner runner(s, &install_stop_signals());
    out = runner.run(points);
  } catch (const io::OutputError& e) {
    std::cerr << "granflow sweep: output failed: " << e.what() << "\n";
    return exit_after_output_failure();
  }
  std::size_t dense = 0, dilute = 0, undecided = 0;
  for (const auto& r : out.rows)
    (r.state == "dense" ? dense : r.state == "dilute" ? dilute : undecided) += 1;
  // The rows hold the extensions too: each counts as a run, not as a point of the plan.
  const std::size_t extensions = out.extended;
  std::printf(
      "sweep: %zu of %zu points finished, %zu longer run%s of undecided ones (%zu run now, %zu "
      "reused): %zu dense, %zu dilute, %zu undecided\n",
      out.rows.size() - extensions, out.planned, extensions, extensions == 1 ? "" : "s", out.ran,
      out.reused, dense, dilute, undecided);
  if (s.reanalyse)
    std::printf("analysed again: %zu of the reused points, %zu changed state\n", out.reanalysed,
                out.changed_state);
  std::printf("table: %s, %s\n", (fs::path(s.dir) / "sweep.csv").c_str(),
              (fs::path(s.dir) / "sweep.h5").c_str());
  if (out.output_failed) return exit_after_output_failure();
  if (out.stop_signal) {
    std::printf(
        "stopped by signal %d: %zu point%s with checkpoints; the same command "
        "continues the sweep\n",
        out.stop_signal, out.interrupted, out.interrupted == 1 ? " waits" : "s wait");
    return exit_code_for_signal(out.stop_signal);
  }
  if (out.failed) {
    std::printf("%zu points failed (see their logs above); the same command retries them\n",
                out.failed);
    return 1;
  }
  return 0;
}

}  // namespace granflow::app

// granflow run SCENE.ini [--set section.key=value ...] [-o FILE]
#include <boost/program_options.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "apps/app_util.hpp"
#include "apps/stop_signals.hpp"
#include "apps/subcommands.hpp"
#include "dem/checkpoint.hpp"
#include "dem/continuation.hpp"
#include "dem/run_driver.hpp"
#include "dem/scene.hpp"
#include "io/hdf5_errors.hpp"
#include "io/output_file.hpp"

namespace po = boost::program_options;

namespace granflow::app {

namespace {

// What a continued run says of its earlier legs' times (checkpoints before 2026-12-21 hold no
// wall time, those before sitting 20 no CPU time: then the times reported count this leg only).
std::string earlier_legs_text(const Checkpoint& ck) {
  if (ck.wall_time_s < 0)
    return " (the checkpoint does not record the wall or CPU time before it: the times reported "
           "count this leg only)";
  char b[200];
  if (ck.cpu_time_s < 0)
    std::snprintf(b, sizeof b,
                  " after %.3f s of wall time (the wall time reported counts both; the checkpoint "
                  "does not record the CPU time before it: the CPU time reported counts this leg)",
                  ck.wall_time_s);
  else
    std::snprintf(b, sizeof b,
                  " after %.3f s of wall time and %.3f s of CPU time (the times reported count "
                  "both)",
                  ck.wall_time_s, ck.cpu_time_s);
  return b;
}

}  // namespace

int cmd_run(int argc, char** argv) {
  po::options_description opts("granflow run options");
  opts.add_options()("help,h", "list the options and every scene key")(
      "scene", po::value<std::string>(),
      "scene file (INI); omitted: all defaults (the paper's scene)")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a scene key: --set section.key=value (repeatable)")(
      "output,o", po::value<std::string>(), "output file (same as --set output.file=...)")(
      "quiet,q", "no progress line")("verbose",
                                     "also print HDF5's own error stack when a write fails")(
      "restart", po::value<std::string>(),
      "continue the run a checkpoint saved (OUTPUT.checkpoint, written every "
      "run.checkpoint_interval_s and on SIGINT/SIGTERM); its scene and output are the "
      "checkpoint's own")(
      "end-checkpoint",
      "on completion keep the run's final state in OUTPUT.end-checkpoint, from which a longer "
      "run of the same scene can continue (--continue)")(
      "continue", po::value<std::string>(),
      "start from the end of the finished run FROM.h5 (run with --end-checkpoint) instead of "
      "from t = 0: the scene must be that run's with a longer run.duration_s and another "
      "output; the result is the longer run made from scratch, bit for bit, at the cost of the "
      "extra time only");
  po::positional_options_description pos;
  pos.add("scene", 1);
  po::variables_map vm;
  if (!parse_command_line(argc, argv, opts, pos, vm, "granflow run")) return 2;
  if (vm.count("help")) {
    std::cout << "usage: granflow run [SCENE.ini] [--set section.key=value ...] [-o FILE]\n\n"
              << opts << "\nScene keys (INI sections and keys; units SI):\n"
              << describe_keys();
    return 0;
  }
  std::vector<std::string> overrides;
  if (vm.count("set")) overrides = vm["set"].as<std::vector<std::string>>();
  if (vm.count("output")) overrides.push_back("output.file=" + vm["output"].as<std::string>());
  io::set_hdf5_diagnostics(vm.count("verbose") > 0);
  const std::string scene_path = vm.count("scene") ? vm["scene"].as<std::string>() : "";
  const bool restart = vm.count("restart") > 0;
  if (restart && (vm.count("scene") || !overrides.empty())) {
    std::cerr << "granflow run: --restart continues the checkpoint's own scene and output; give "
                 "no scene, --set or -o with it\n";
    return 2;
  }
  const bool continuing = vm.count("continue") > 0;
  if (restart && continuing) {
    std::cerr << "granflow run: --restart and --continue exclude each other\n";
    return 2;
  }
  try {
    RunOptions ro;
    ro.keep_end_checkpoint = vm.count("end-checkpoint") > 0;
    Scene scene;
    if (continuing) {
      const std::string from = vm["continue"].as<std::string>();
      scene = load_scene(scene_path, overrides);
      io::check_output_path(scene.output_file, {scene_path, from, end_checkpoint_path(from)},
                            "output.file");
      prepare_continuation(from, scene);
      ro.restart_from = checkpoint_path(scene.output_file);
      std::cerr << "granflow run: continuing '" << from << "' as '" << scene.output_file
                << "' from t = " << read_checkpoint(ro.restart_from).sim_time_s << " s\n";
    } else if (restart) {
      ro.restart_from = vm["restart"].as<std::string>();
      const Checkpoint ck = read_checkpoint(ro.restart_from);
      scene = scene_from_text(ck.scene_text, ck.overrides, ck.scene_origin);
      if (!std::filesystem::exists(ck.trajectory))
        throw CheckpointError("the trajectory '" + ck.trajectory + "' that '" + ro.restart_from +
                              "' continues is gone");
      std::cerr << "granflow run: continuing '" << ck.trajectory << "' from t = " << ck.sim_time_s
                << " s" << earlier_legs_text(ck) << "\n";
    } else {
      scene = load_scene(scene_path, overrides);
      io::check_output_path(scene.output_file, {scene_path}, "output.file");
    }
    ro.log = &std::cerr;
    ro.progress = !vm.count("quiet");
    ro.stop_request = &install_stop_signals();
    const RunSummary r = run_scene(scene, ro);
    std::printf("status: %s\n", r.status.c_str());
    std::printf(
        "simulated %.4g s in %lld steps (dt = %.4g s), wall %.1f s (CPU %.1f s), %.3g "
        "particle-steps/s\n",
        r.sim_time_s, static_cast<long long>(r.steps), r.dt_s, r.wall_time_s, r.cpu_time_s,
        r.particle_steps_per_s);
    std::printf("particles: %zu present, %lld inserted, %lld removed through the exit\n",
                r.particles, static_cast<long long>(r.inserted), static_cast<long long>(r.removed));
    std::printf("outflow rate (second half of the run): %.1f grains/s\n", r.outflow_rate_per_s);
    std::printf("achieved inflow rate: %.1f grains/s; max overlap seen: %.3g R\n",
                r.achieved_inflow_per_s, r.max_overlap_over_radius);
    if (r.frames) std::printf("wrote %zu frames to %s\n", r.frames, r.output_path.c_str());
    if (r.interrupted) {
      const int signal = ro.stop_request->load();
      std::fprintf(stderr,
                   "granflow run: interrupted by signal %d at t = %.6g s of %.6g s; the trajectory "
                   "up to there is in '%s' (status 'interrupted'); '%s' was left as it was. "
                   "Continue with: granflow run --restart %s\n",
                   signal, r.sim_time_s, scene.duration_s, r.output_path.c_str(),
                   scene.output_file.c_str(), r.checkpoint.c_str());
      return exit_code_for_signal(signal);
    }
    if (r.stopped_by_guard) {
      std::fprintf(stderr, "granflow run: stopped by the stability guard: %s\n", r.status.c_str());
      return 3;
    }
    return 0;
  } catch (const SceneError& e) {
    std::cerr << "granflow run: bad scene: " << e.what() << "\n";
    return 2;
  } catch (const io::OutputPathError& e) {
    std::cerr << "granflow run: bad output path: " << e.what() << "\n";
    return 2;
  } catch (const CheckpointError& e) {
    std::cerr << "granflow run: cannot " << (continuing ? "continue" : "restart") << ": "
              << e.what() << "\n";
    return 2;
  } catch (const io::OutputError& e) {
    std::cerr << "granflow run: output failed: " << e.what() << "\n";
    return exit_after_output_failure();
  } catch (const std::exception& e) {
    std::cerr << "granflow run: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace granflow::app

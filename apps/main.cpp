// granflow: one command with subcommands, like git.
#include <cstdio>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>

#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "apps/mpi_runs.hpp"
#include "apps/subcommands.hpp"
#include "io/cpu_features.hpp"
#include "io/hdf5_errors.hpp"

namespace {
// Freed memory stays with the process instead of going back to the system at every free: each
// frame's chunks are compressed by HDF5's deflate filter into buffers it allocates and frees,
// and glibc gave the top of the heap back after each frame (27 brk calls a frame) and faulted
// its pages in again at the next: 3.6% of the README's run (bench/README.md, "The output's
// cost"). Buffers up to 32 MiB come from the heap; up to 64 MiB of free heap is kept.
void keep_freed_memory() {
#ifdef __GLIBC__
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
#endif
}

void usage(std::FILE* out) {
  std::fprintf(
      out,
      "usage: granflow <command> [options]\n\n"
      "commands:\n"
      "  run     run a DEM scene, write an H5MD trajectory (granflow run --help)\n"
      "  bench   engine throughput in particle-steps per second per core\n"
      "  check-stability  a scene's time step and contact law on its own extreme impacts\n"
      "  convergence  error against run time for dt, stiffness softening, ...\n"
      "  cg      coarse-grained density, velocity, temperature, stress fields\n"
      "  fit     Beverloo / Mankoc / Hou-scaling fits of (exit, rate) tables\n"
      "  predict critical exit size from the pile-height flux model\n"
      "  sweep   run a scene over a grid of keys and seeds, side by side; dilute or dense\n"
      "  critical  the critical exit size (or inflow) by bisection, beside the model's\n"
      "  study   the paper's study from a study file: sweep, d_c, figures, summary\n"
      "  export  a LAMMPS input deck for a scene (granflow export lammps SCENE -o DIR)\n"
      "\n'granflow <command> --help' describes each command.\n");
}
}  // namespace

int main(int argc, char** argv) {
  keep_freed_memory();
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  // HDF5 prints its error stack on every failed call; each command reports errors itself
  // (run and cg show the stack with --verbose).
  granflow::io::set_hdf5_diagnostics(false);
  if (const std::string bad = granflow::avx512_setting_error(); !bad.empty()) {
    std::fprintf(stderr, "granflow: %s\n", bad.c_str());
    return 2;
  }
  const std::string cmd = argv[1];
  if (cmd == "-h" || cmd == "--help" || cmd == "help") {
    usage(stdout);
    return 0;
  }
  if (cmd == "--version") {
    std::printf("granflow %s\n", GRANFLOW_VERSION);
    return 0;
  }
  if (cmd == "run") return granflow::app::cmd_run(argc - 1, argv + 1);
  if (cmd == "bench") return granflow::app::cmd_bench(argc - 1, argv + 1);
  if (cmd == "check-stability") return granflow::app::cmd_check_stability(argc - 1, argv + 1);
  if (cmd == "convergence") return granflow::app::cmd_convergence(argc - 1, argv + 1);
  if (cmd == "cg") return granflow::app::cmd_cg(argc - 1, argv + 1);
  if (cmd == "fit") return granflow::app::cmd_fit(argc - 1, argv + 1);
  if (cmd == "study" || cmd == "critical" || cmd == "sweep") {
    // Under mpirun, rank 0 runs the command and the other ranks run what it hands them.
    std::optional<granflow::app::MpiRuns> mpi;
    try {
      mpi.emplace();
    } catch (const std::runtime_error& e) {
      std::fprintf(stderr, "granflow %s: %s\n", cmd.c_str(), e.what());
      return 2;
    }
    if (mpi->serves_runs()) return mpi->serve();
    if (cmd == "study") return granflow::app::cmd_study(argc - 1, argv + 1);
    if (cmd == "critical") return granflow::app::cmd_critical(argc - 1, argv + 1);
    return granflow::app::cmd_sweep(argc - 1, argv + 1);
  }
  if (cmd == "export") return granflow::app::cmd_export(argc - 1, argv + 1);
  if (cmd == "predict") return granflow::app::cmd_predict(argc - 1, argv + 1);
  std::fprintf(stderr, "granflow: unknown command '%s'\n\n", cmd.c_str());
  usage(stderr);
  return 2;
}

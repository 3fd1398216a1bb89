#include "apps/bench_busy_core.hpp"

#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "io/adaptive_team.hpp"
#include "dem/run_driver.hpp"
#include "dem/scene.hpp"

namespace granflow::app {

namespace {

// A child that spins on CPU 1 until it is killed.
pid_t spin_on_cpu1() {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(1, &set);
  sched_setaffinity(0, sizeof set, &set);
  volatile unsigned long x = 0;
  for (;;) x = x + 1;
}

}  // namespace

int bench_busy_core(double duration_s) {
  if (affinity_cores() < 2) {
    std::printf("busy-core: this process may use %d core; the case needs 2\n", affinity_cores());
    return 0;
  }
  // The default scene softened 100x (physics.md 7) fed 20000 grains/s through an 80 mm band
  // (as tests/test_channel_run.cpp's thread-count test): past the 1024 grains at which the
  // loops run in parallel within 0.06 s, about 4000 after 0.2 s.
  auto run = [&](int threads) {
    const Scene s = scene_from_text(
        "", {"contact.stiffness_scale=100", "inflow.rate_per_s=20000", "inflow.band_height_m=0.08",
             "inflow.fixed_n=0", "run.duration_s=" + std::to_string(duration_s),
             "run.threads=" + std::to_string(threads)});
    RunOptions o;
    o.write_output = false;
    o.progress = false;
    return run_scene(s, o);
  };
  std::printf(
      "busy-core: %.2g s of the default scene softened 100x, fed 20000 grains/s; particle-steps "
      "per second\n%-22s %12s %12s %12s %16s\n",
      duration_s, "", "1 thread", "2 threads", "adaptive (0)", "adaptive / 1");
  for (bool busy : {false, true}) {
    const pid_t spinner = busy ? spin_on_cpu1() : 0;
    const RunSummary one = run(1), two = run(2), adaptive = run(0);
    if (spinner > 0) {
      kill(spinner, SIGKILL);
      waitpid(spinner, nullptr, 0);
    }
    std::printf("%-22s %12.3g %12.3g %12.3g %16.2f\n",
                busy ? "CPU 1 kept busy" : "as the machine is", one.particle_steps_per_s,
                two.particle_steps_per_s, adaptive.particle_steps_per_s,
                adaptive.particle_steps_per_s / one.particle_steps_per_s);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace granflow::app

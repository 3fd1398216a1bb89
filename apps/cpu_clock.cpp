#include "apps/cpu_clock.hpp"

#include <algorithm>
#include <chrono>

#if defined(__linux__) && defined(__x86_64__)
#include <pthread.h>
#include <sched.h>
#define GRANFLOW_CPU_CLOCK 1
#endif

namespace granflow::app {

namespace {

#ifdef GRANFLOW_CPU_CLOCK
// One add per cycle: each depends on the last, so neither the out-of-order core nor the
// compiler can overlap them.
double dependent_adds_per_ns(unsigned long adds) {
  unsigned long x = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (unsigned long i = 0; i < adds; ++i) asm volatile("add $1, %0" : "+r"(x));
  const double ns =
      std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
  return static_cast<double>(adds) / ns;
}
#endif

}  // namespace

std::vector<CpuClock> measure_cpu_clocks() {
  std::vector<CpuClock> clocks;
#ifdef GRANFLOW_CPU_CLOCK
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (pthread_getaffinity_np(pthread_self(), sizeof allowed, &allowed) != 0) return clocks;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (!CPU_ISSET(cpu, &allowed)) continue;
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    if (pthread_setaffinity_np(pthread_self(), sizeof one, &one) != 0) continue;
    // Best of two 1e8-add runs (about 30 ms each at 3.5 GHz): a run the machine disturbs only
    // reads slower.
    const double ghz =
        std::max(dependent_adds_per_ns(100'000'000UL), dependent_adds_per_ns(100'000'000UL));
    clocks.push_back({cpu, ghz});
  }
  pthread_setaffinity_np(pthread_self(), sizeof allowed, &allowed);
#endif
  return clocks;
}

double speed_up_bound(std::vector<CpuClock> clocks, int threads) {
  if (clocks.empty() || threads < 1) return 0.0;
  std::sort(clocks.begin(), clocks.end(),
            [](const CpuClock& a, const CpuClock& b) { return a.ghz > b.ghz; });
  double sum = 0.0;
  for (std::size_t k = 0; k < clocks.size() && k < static_cast<std::size_t>(threads); ++k)
    sum += clocks[k].ghz;
  return sum / clocks.front().ghz;
}

}  // namespace granflow::app

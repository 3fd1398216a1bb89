// Each CPU's clock, for reading a multi-thread speed-up on a shared machine: its vCPUs need not
// run at one speed (the development host's second vCPU ran at 2.0-2.6 GHz for hours while the
// first ran at 3.6), and then no split of the work can beat the bound below.
#pragma once

#include <vector>

namespace granflow::app {

struct CpuClock {
  int cpu;     // as the kernel numbers it
  double ghz;  // dependent integer adds per nanosecond (one per cycle)
};

// The clock of each CPU this process may run on, one at a time (the calling thread is pinned
// to each in turn, about 0.1 s per CPU, then given its old CPU set back). Empty where it cannot
// be measured (not Linux on x86-64).
std::vector<CpuClock> measure_cpu_clocks();

// The largest speed-up `threads` threads can have over one thread on the fastest CPU, if each
// runs on its own CPU: the sum of the `threads` fastest clocks over the fastest. 0 if `clocks`
// is empty.
double speed_up_bound(std::vector<CpuClock> clocks, int threads);

}  // namespace granflow::app
